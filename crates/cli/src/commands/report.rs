//! `ddgame report`: the main job — check the data, sweep the horizons, compare with the known
//! game, write the JSON report and the figures, and print a short summary.

use std::path::PathBuf;

use clap::Args;
use ddgame_engine::{report, ReportDoc, ReportOptions};

use super::load;
use crate::error::CliError;
use crate::output::terminal_safe;

#[derive(Args, Debug)]
/// Arguments of `report`.
pub struct ReportArgs {
    /// The problem file.
    pub file: PathBuf,
    #[command(flatten)]
    /// What the report computes.
    pub opts: ReportOptions,
    /// Folder for report.json and the figures (created if missing).
    #[arg(long, value_name = "DIR", default_value = "out")]
    pub out_dir: PathBuf,
    #[command(flatten)]
    /// How the figures are drawn.
    pub figure: super::plots::FigureArgs,
}

/// The files `report` writes into `--out-dir`.
const REPORT_FILES: [&str; 9] = [
    "report.json",
    "gains.svg",
    "gains.png",
    "costs.svg",
    "costs.png",
    "singular_values.svg",
    "singular_values.png",
    "nash_gap.svg",
    "nash_gap.png",
];

/// Runs `report`.
pub fn run(a: ReportArgs, quiet: bool) -> Result<(), CliError> {
    for name in REPORT_FILES {
        crate::output::refuse_overwrite(&a.file, &a.out_dir.join(name), "--out-dir")?;
    }
    let game = load(&a.file)?;
    let (doc, rank) =
        super::sweep::with_progress(a.opts.settings.method, a.opts.t_max, quiet, |progress| {
            report(&game, &a.opts, progress)
        })?;
    std::fs::create_dir_all(&a.out_dir)
        .map_err(|e| CliError::input(format!("--out-dir {}: {e}", a.out_dir.display())))?;
    let mut written = super::plots::sweep_figures(&a.out_dir, &game, &doc.sweep, &a.figure)?;
    written.extend(super::plots::nash_gap(
        &a.out_dir, &game, &doc.sweep, &a.figure,
    )?);
    written.extend(super::plots::singular_values(
        &a.out_dir,
        &rank,
        &game,
        &a.opts.data,
        &a.figure,
    )?);
    let json = a.out_dir.join("report.json");
    crate::output::emit("report", &doc, Some(&json), crate::output::Format::Json)?;
    written.insert(0, json);
    if !quiet {
        print!("{}", summary(&game, &doc, &written));
    }
    Ok(())
}

fn fmt_row(v: &[f64]) -> String {
    let cells: Vec<String> = v.iter().map(|x| format!("{x:7.3}")).collect();
    format!("[{}]", cells.join(","))
}

/// A player's name as the summary prints it: control characters escaped, and at most
/// [`NAME_CHARS`] characters (an ellipsis after), so one name cannot flood the terminal.
fn name(name: &str) -> String {
    const NAME_CHARS: usize = 40;
    let safe = terminal_safe(name);
    match safe.char_indices().nth(NAME_CHARS) {
        Some((k, _)) => format!("{}…", &safe[..k]),
        None => safe.into_owned(),
    }
}

/// Why the summary has no known-game column, if it has none.
fn no_known_game(game: &ddgame_game::Game, s: &ddgame_engine::SweepDoc) -> Option<&'static str> {
    if s.known_cost.is_some() {
        return None;
    }
    Some(match &game.system {
        None => "the file gives no \"system\"",
        Some(sys) if sys.x1.is_none() => "the file's \"system\" gives no \"x1\"",
        Some(_) => "the known game has no cost at x1 (its infinite-horizon equilibrium gives none)",
    })
}

/// The human summary printed by `report`.
fn summary(game: &ddgame_game::Game, doc: &ReportDoc, written: &[PathBuf]) -> String {
    let (c, s) = (&doc.check, &doc.sweep);
    let mut out = String::new();
    out.push_str(&format!(
        "data: order n = {}, lag = {}, t_limit {} {} (T_ini = {}); initial data {} (residual {:.1e})\n",
        c.order,
        c.lag,
        // A capped search found a lower bound (limit_reason says where it stopped).
        if c.t_limit_capped { "≥" } else { "=" },
        c.t_limit,
        c.t_ini,
        if c.initial_consistent { "consistent" } else { "INCONSISTENT" },
        c.initial_residual
    ));
    let noise = &s.estimate.noise;
    if !noise.exact {
        let sigma: Vec<String> = noise.sigma.iter().map(|v| format!("{v:.2e}")).collect();
        let snr: Vec<String> = noise
            .snr_db
            .iter()
            .map(|v| v.map_or("–".into(), |v| format!("{v:.0}")))
            .collect();
        out.push_str(&format!(
            "noise: σ̂ = [{}] per output (SNR [{}] dB); estimator {}\n",
            sigma.join(", "),
            snr.join(", "),
            format!("{:?}", s.estimate.estimator).to_lowercase()
        ));
    }
    for w in &c.warnings {
        out.push_str(&format!("warning: {}\n", terminal_safe(w)));
    }
    for n in &doc.notes {
        out.push_str(&format!("note: {}\n", terminal_safe(n)));
    }
    out.push_str(&format!(
        "sweep T = 1..{} ({}): {}\n",
        s.horizons.len(),
        format!("{:?}", s.method).to_lowercase(),
        s.message
    ));
    // Show the strategy where the gains have settled; Algorithm 2's first stop may be early.
    let pick = s
        .settled_horizon
        .or(s.selected_horizon)
        .unwrap_or(s.horizons.len());
    let h = &s.horizons[pick - 1];
    let last = s.horizons.last().expect("at least one horizon");
    let offsets = game.input_offsets();
    let mut shown = vec![pick];
    if last.horizon != pick {
        shown.push(last.horizon);
    }
    for t in shown {
        let h = &s.horizons[t - 1];
        out.push_str(&format!("strategy at T = {t}: u^i_t = K^i U_0(t) + L^i (U_0(t): last T_ini inputs, then outputs, oldest first)\n"));
        for (i, pl) in game.players.iter().enumerate() {
            for r in offsets[i]..offsets[i] + pl.inputs {
                out.push_str(&format!(
                    "  {:<10} K = {}  L = {:7.3}\n",
                    name(&pl.name),
                    fmt_row(&h.k1[r]),
                    h.l1[r]
                ));
            }
        }
    }
    out.push_str(if noise.exact {
        "closed-loop cost J̃^i(T):\n"
    } else {
        "closed-loop cost J̃^i(T), on the predictors (under noise the true system's may differ):\n"
    });
    for (i, pl) in game.players.iter().enumerate() {
        let show = |x: Option<f64>| {
            x.map(|v| format!("{v:.6}"))
                .unwrap_or_else(|| "non-finite".into())
        };
        let known = s
            .known_cost
            .as_ref()
            .map(|k| match k[i] {
                Some(v) => format!("   known game J^i(x1) = {v:.6}"),
                None => "   known game J^i(x1) unbounded".into(),
            })
            .unwrap_or_default();
        out.push_str(&format!(
            "  {:<10} T = {pick}: {}   T = {}: {}{known}\n",
            name(&pl.name),
            show(h.closed_loop_cost[i]),
            last.horizon,
            show(last.closed_loop_cost[i])
        ));
    }
    if let Some(why) = no_known_game(game, s) {
        out.push_str(&format!("known game J^i(x1): not compared, {why}\n"));
    }
    if let Some(ts) = &s.true_system {
        out.push_str(
            "on the true system: each player's cost and ε-Nash gap (the most a deviation saves)\n",
        );
        for (i, pl) in game.players.iter().enumerate() {
            let at = |t: usize| {
                let h = &ts.horizons[t - 1];
                match (h.cost[i], h.regret[i]) {
                    (Some(c), Some(r)) => format!("{c:.6} (gap {r:.1e})"),
                    _ => "unbounded".into(),
                }
            };
            out.push_str(&format!(
                "  {:<10} T = {pick}: {}   T = {}: {}\n",
                name(&pl.name),
                at(pick),
                last.horizon,
                at(last.horizon)
            ));
        }
    }
    let divergent: Vec<String> = s
        .horizons
        .iter()
        .filter(|h| h.divergent)
        .map(|h| h.horizon.to_string())
        .collect();
    if !divergent.is_empty() {
        out.push_str(&format!(
            "divergent closed loops at T = {}\n",
            divergent.join(", ")
        ));
    }
    out.push_str("wrote:\n");
    for p in written {
        out.push_str(&format!("  {}\n", terminal_safe(&p.display().to_string())));
    }
    out
}
