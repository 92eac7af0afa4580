//! `ddgame init`: a problem file from a recorded u and y in one step.

use std::path::{Component, Path, PathBuf};

use clap::Args;
use ddgame_engine::{init, InitDoc, InitOptions};

use crate::error::CliError;
use crate::output::{emit, Format};

#[derive(Args, Debug)]
/// Arguments of `init`.
pub struct InitArgs {
    #[command(flatten)]
    /// The record and the players.
    pub opts: InitOptions,
    /// Write the problem file here (default: print it); the data files are named relative to
    /// its folder.
    #[arg(long, short, value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// Replace an existing --output file (by default it is kept and init refuses).
    #[arg(long)]
    pub force: bool,
}

/// Runs `init`.
pub fn run(a: InitArgs, quiet: bool) -> Result<(), CliError> {
    let base_dir = match &a.output {
        Some(out) => {
            for (flag, data) in [("--u", &a.opts.u), ("--y", &a.opts.y)] {
                if crate::output::same_file(out, data) {
                    return Err(CliError::input(format!(
                        "--output {}: is the data file given to {flag}; choose another file",
                        out.display()
                    )));
                }
            }
            if out.exists() && !a.force {
                return Err(CliError::input(format!(
                    "--output {}: exists; pass --force to replace it",
                    out.display()
                )));
            }
            match out.parent() {
                Some(dir) if !dir.as_os_str().is_empty() => dir.to_path_buf(),
                _ => PathBuf::from("."),
            }
        }
        None => PathBuf::from("."),
    };
    let u = relative("--u", &a.opts.u, &base_dir)?;
    let y = relative("--y", &a.opts.y, &base_dir)?;
    let (file, doc) = init(&a.opts, &base_dir, [&u, &y])?;
    emit("problem", &file, a.output.as_deref(), Format::Json)?;
    if !quiet {
        eprint!("{}", summary(&doc));
    }
    Ok(())
}

/// What `init` found and what is left to the user, for stderr (stdout may hold the file).
fn summary(doc: &InitDoc) -> String {
    let mut out = format!(
        "init: {} samples, m = {}, p = {}; order n = {}, lag = {}: T_ini = {} (t_limit = {})\n",
        doc.samples, doc.inputs, doc.outputs, doc.order, doc.lag, doc.t_ini, doc.t_limit
    );
    for w in &doc.warnings {
        out.push_str(&format!("warning: {}\n", crate::output::terminal_safe(w)));
    }
    out.push_str(&format!(
        "placeholders to replace with the game's costs: {}\n",
        doc.placeholders.join(", ")
    ));
    out
}

/// `target` as a path relative to the folder `base`, as the problem file will name it.
fn relative(flag: &str, target: &Path, base: &Path) -> Result<String, CliError> {
    let canonical = |p: &Path, what: &str| {
        std::fs::canonicalize(p)
            .map_err(|e| CliError::input(format!("{what} {}: {e}", p.display())))
    };
    let target = canonical(target, flag)?;
    let base = canonical(base, "--output folder")?;
    let (t, b): (Vec<Component>, Vec<Component>) =
        (target.components().collect(), base.components().collect());
    let common = t.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let mut rel = PathBuf::new();
    for _ in common..b.len() {
        rel.push("..");
    }
    for c in &t[common..] {
        rel.push(c);
    }
    rel.into_os_string().into_string().map_err(|p| {
        CliError::input(format!(
            "{flag} {}: the path is not UTF-8, which a problem file cannot hold",
            PathBuf::from(p).display()
        ))
    })
}
