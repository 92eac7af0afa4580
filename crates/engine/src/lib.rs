//! # ddgame-engine — the commands of ddgame as library calls
//!
//! The top of ddgame's library stack, shared by the `ddgame` command line and the Python
//! package: each command (`check`, `solve`, `known`, `sweep`, `play`, `verify`, `simulate`, `report`)
//! is one function from a validated [`Game`](ddgame_game::Game) and an options struct to a
//! result document. The option fields are the command line's flags (`rank_tol` is
//! `--rank-tol`, with the same defaults), the documents are what the command line prints as
//! JSON (interface.md), and every failure is an [`Error`] that says whether the input or the
//! computation is at fault and names the field or flag.
//!
//! ```no_run
//! use ddgame_engine::{solve, SolveOptions};
//! use ddgame_game::problem::ProblemFile;
//!
//! let game = ProblemFile::load("testdata/paper/problem.json".as_ref())?;
//! let doc = solve(&game, &SolveOptions { horizon: 50, ..Default::default() })?;
//! println!("{}", serde_json::to_string_pretty(&doc)?);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Options also come from JSON objects ([`options_from_json`]), which is how the Python
//! package passes keyword arguments: an unknown key is an error that names it.

#![warn(missing_docs)]

mod bootstrap;
mod check;
mod error;
mod evaluate;
pub mod finite;
mod init;
mod known;
mod options;
mod play;
mod report;
mod simulate;
mod solve;
mod sweep;
mod verify;

pub use bootstrap::{
    BootstrapDoc, BootstrapOptions, CostSpread, ReferenceCheck, BIAS_LEVEL, MAX_REPLICATES,
    MIN_SEGMENTS,
};
pub use check::{check, CheckDoc, CheckOptions, ProbeDoc};
pub use error::{Error, ErrorKind};
pub use evaluate::{true_system, TrueHorizon, TrueSystemDoc};
pub use init::{init, parse_t_ini, InitDoc, InitOptions, TIni, PLACEHOLDER};
pub use known::{known, KnownDoc, KnownOptions};
pub use options::{non_negative, positive, DataOptions, DEFAULT_INITIAL_TOL, DEFAULT_MAX_ELEMENTS};
pub use play::{play, PlayOptions};
pub use report::{report, ReportDoc, ReportOptions};
pub use simulate::{simulate, ProcessChannel, SimulateOptions};
pub use solve::{solve, SolveDoc, SolveOptions, DEFAULT_MAX_CONDITION};
pub use sweep::{known_cost, sweep, SweepDoc, SweepMethod, SweepOptions, SweepSettings};
pub use verify::{
    read_profile, verify, verify_profile, Certificate, GameKind, PlayerRegret, Profile,
    ProfileSource, ProfileStage, VerifyDoc, VerifyOptions,
};

use serde::de::DeserializeOwned;
use serde::Serialize;

/// Options of type `T` from a JSON object of option names (the command line's flags with `_`
/// for `-`), missing ones at their defaults. A key that is no option of `T`, or a value of the
/// wrong type, is an input error that names it.
pub fn options_from_json<T: Serialize + DeserializeOwned>(
    value: serde_json::Value,
) -> Result<T, Error> {
    let given: Vec<String> = match &value {
        serde_json::Value::Object(map) => map.keys().cloned().collect(),
        serde_json::Value::Null => Vec::new(),
        _ => return Err(Error::input("options: expected an object of option names")),
    };
    let value = if value.is_null() {
        serde_json::Value::Object(Default::default())
    } else {
        value
    };
    let opts: T =
        serde_json::from_value(value).map_err(|e| Error::input(format!("options: {e}")))?;
    // Every field serializes, so the options written back hold exactly the known names.
    let known = serde_json::to_value(&opts).map_err(|e| Error::input(format!("options: {e}")))?;
    if let Some(unknown) = given.iter().find(|k| known.get(k.as_str()).is_none()) {
        let mut names: Vec<&String> = known
            .as_object()
            .map(|m| m.keys().collect())
            .unwrap_or_default();
        names.sort();
        let names: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
        return Err(Error::input(format!(
            "{unknown}: no such option (options: {})",
            names.join(", ")
        )));
    }
    Ok(opts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_from_json_fills_defaults_and_names_unknown_keys() {
        let o: SweepOptions =
            options_from_json(serde_json::json!({"t_max": 7, "rank_tol": 1e-9})).unwrap();
        assert_eq!(o.t_max, 7);
        assert_eq!(o.data.rank_tol, Some(1e-9));
        assert_eq!(o.settings, SweepSettings::default());
        let e = options_from_json::<SweepOptions>(serde_json::json!({"t_maxx": 7})).unwrap_err();
        assert_eq!(e.kind, ErrorKind::Input);
        assert!(
            e.message.starts_with("t_maxx: no such option"),
            "{}",
            e.message
        );
        let e = options_from_json::<SolveOptions>(serde_json::json!({"horizon": "x"})).unwrap_err();
        assert!(
            e.message.contains("horizon") || e.message.contains("invalid type"),
            "{}",
            e.message
        );
        let o: CheckOptions = options_from_json(serde_json::Value::Null).unwrap();
        assert_eq!(o, CheckOptions::default());
    }
}
