//! `ddgame verify`: the Nash certificate of a profile — each player's regret.

use std::path::PathBuf;

use clap::Args;
use ddgame_engine::{verify, GameKind, ProfileSource, VerifyDoc, VerifyOptions};

use super::{load, OutputArgs};
use crate::error::CliError;

#[derive(Args, Debug)]
/// Arguments of `verify`.
pub struct VerifyArgs {
    /// The problem file.
    pub file: PathBuf,
    #[command(flatten)]
    /// Which profile, in which game.
    pub opts: VerifyOptions,
    #[command(flatten)]
    /// Where the result goes.
    pub out: OutputArgs,
}

/// Runs `verify`.
pub fn run(a: VerifyArgs, quiet: bool) -> Result<(), CliError> {
    let game = load(&a.file)?;
    let doc = verify(&game, &a.opts)?;
    if !quiet {
        eprintln!("{}", summary(&doc));
    }
    a.out.emit("verify", &doc)
}

/// One line: which profile, and the largest regret on each model of the game.
fn summary(doc: &VerifyDoc) -> String {
    let what = match (doc.profile, doc.horizon) {
        (ProfileSource::Equilibrium, Some(t)) => format!("Algorithm 1's equilibrium, T = {t}"),
        (ProfileSource::Receding, Some(t)) => format!("receding-horizon profile, T = {t}"),
        (_, Some(t)) => format!("profile from file, T = {t}"),
        (_, None) => "stationary profile from file".to_string(),
    };
    let game = match doc.game {
        GameKind::Finite => "finite game",
        GameKind::Infinite => "infinite-horizon game",
    };
    let show = |c: &ddgame_engine::Certificate| match (c.max_regret, c.max_relative) {
        (Some(r), Some(rel)) => format!("max regret {r:.3e} (relative {rel:.3e})"),
        _ => "regret undefined (an unbounded cost)".to_string(),
    };
    let mut line = format!(
        "verify: {what} in the {game}: predictors {}",
        show(&doc.predictors)
    );
    if let Some(t) = &doc.true_system {
        line.push_str(&format!("; true system {}", show(t)));
    }
    line
}
