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
    let sweep_doc = sweep(
        game,
        &SweepOptions {
            t_max: opts.t_max,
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
        },
        rank,
    ))
}
