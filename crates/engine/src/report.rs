//! `report`: the main job's computations — the check and the sweep together.

use ddgame_game::Game;
use ddgame_hankel::RankReport;
use serde::{Deserialize, Serialize};

use crate::check::{check, CheckDoc, CheckOptions};
use crate::sweep::{sweep, SweepDoc, SweepOptions, SweepSettings};
use crate::{DataOptions, Error};

/// Options of `report`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default)]
pub struct ReportOptions {
    /// Largest horizon swept (at most t_limit).
    #[cfg_attr(feature = "clap", arg(long, default_value_t = 50))]
    pub t_max: usize,
    /// How the sweep runs.
    #[cfg_attr(feature = "clap", command(flatten))]
    #[serde(flatten)]
    pub settings: SweepSettings,
    /// How the data are judged.
    #[cfg_attr(feature = "clap", command(flatten))]
    #[serde(flatten)]
    pub data: DataOptions,
}

impl Default for ReportOptions {
    fn default() -> Self {
        ReportOptions {
            t_max: 50,
            settings: SweepSettings::default(),
            data: DataOptions::default(),
        }
    }
}

/// report.json: the check and the sweep together.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct ReportDoc {
    /// What `check` prints.
    pub check: CheckDoc,
    /// What `sweep` prints.
    pub sweep: SweepDoc,
    /// What the report changed of what it was asked, and why (e.g. `--t-max` capped at t_limit).
    #[serde(default)]
    pub notes: Vec<String>,
}

/// The check and the sweep of the main job, and the rank report behind the check.
pub fn report(
    game: &Game,
    opts: &ReportOptions,
    progress: Option<&(dyn Fn() + Sync)>,
) -> Result<(ReportDoc, RankReport), Error> {
    let (check_doc, rank) = check(
        game,
        &CheckOptions {
            data: opts.data.clone(),
            ..Default::default()
        },
    )?;
    // The main job answers what the data support rather than fail on a horizon too long. A
    // t_limit the probe budget capped is only a lower bound: the sweep then judges for itself.
    let mut notes = Vec::new();
    let t_limit = check_doc.t_limit;
    let t_max = if opts.t_max > t_limit && t_limit > 0 && !check_doc.t_limit_capped {
        notes.push(format!(
            "--t-max {} capped at t_limit = {t_limit}, the longest horizon the data support",
            opts.t_max
        ));
        t_limit
    } else {
        opts.t_max
    };
    let sweep_doc = sweep(
        game,
        &SweepOptions {
            t_max,
            settings: opts.settings.clone(),
            data: opts.data.clone(),
            ..Default::default()
        },
        progress,
    )?;
    Ok((
        ReportDoc {
            check: check_doc,
            sweep: sweep_doc,
            notes,
        },
        rank,
    ))
}
