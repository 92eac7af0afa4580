//! The command line end to end, arguments and files together: the input is split at NUL bytes
//! into a problem file, a data file (`d.csv`, which the problem file may name) and the
//! arguments; byte 0 picks the command. The files are written into the scratch folder (the
//! working directory of the run), and `ddgame_cli::commands::run` runs the parsed command line
//! as the binary would. It may refuse (exit 1 or 2), never panic; a result written with
//! `--output` is whole JSON or bincode.
#![no_main]

use std::sync::Once;

use clap::Parser;
use ddgame_cli::commands::{self, Cli};
use libfuzzer_sys::fuzz_target;

const COMMANDS: [&str; 8] = [
    "check", "solve", "known", "sweep", "play", "simulate", "show", "report",
];

/// Whether an argument keeps the run cheap and inside the scratch folder: no paths out of it,
/// and no count above 64 (horizons, steps and lengths drive the run time, not what is tested).
fn harmless(arg: &str) -> bool {
    let path_ok = !arg.contains('/') && !arg.contains("..") && !arg.contains('\0');
    let counts_ok = arg
        .split(|c: char| !c.is_ascii_digit())
        .filter(|d| !d.is_empty())
        .all(|d| d.len() <= 2 && d.parse::<u32>().is_ok_and(|n| n <= 64));
    path_ok && counts_ok
}

fuzz_target!(|data: &[u8]| {
    let dir = ddgame_fuzz::scratch_dir("cli");
    static CWD: Once = Once::new();
    CWD.call_once(|| {
        ddgame_fuzz::write_fixtures(dir);
        std::env::set_current_dir(dir).expect("enter the scratch folder");
    });
    let Some((&pick, rest)) = data.split_first() else {
        return;
    };
    let mut parts = rest.split(|&b| b == 0);
    let problem = parts.next().unwrap_or_default();
    let data_file = parts.next().unwrap_or_default();
    let mut args: Vec<String> = Vec::new();
    for part in parts.take(12) {
        let Ok(arg) = std::str::from_utf8(part) else {
            return;
        };
        if !harmless(arg) {
            return;
        }
        args.push(arg.to_string());
    }
    // Problem files that name files outside the scratch folder are not run.
    if let Ok(text) = std::str::from_utf8(problem) {
        if let Ok(file) = ddgame_game::problem::ProblemFile::from_json(text) {
            if !ddgame_fuzz::names_only_local_files(&file) {
                return;
            }
        }
    }
    ddgame_game::source::write_atomic(&dir.join("p.json"), problem).expect("write p.json");
    ddgame_game::source::write_atomic(&dir.join("d.csv"), data_file).expect("write d.csv");
    let _ = std::fs::remove_file(dir.join("out"));
    let command = COMMANDS[usize::from(pick) % COMMANDS.len()];
    let mut argv: Vec<String> = vec!["ddgame".into(), "--quiet".into(), command.into()];
    argv.push(if command == "show" { "d.csv" } else { "p.json" }.into());
    argv.extend(args);
    let cli = match Cli::try_parse_from(&argv) {
        Ok(cli) => cli,
        Err(e) => {
            ddgame_fuzz::note!("{argv:?}: usage: {}", e.kind());
            return;
        }
    };
    match commands::run(cli) {
        Ok(()) => ddgame_fuzz::note!("{argv:?}: Ok"),
        Err(e) => {
            assert!(matches!(e.exit_code(), 1 | 2));
            assert!(!e.message.is_empty());
            ddgame_fuzz::note!("{argv:?}: exit {}: {}", e.exit_code(), e.message);
        }
    }
    // A result written to `out` is whole: JSON that parses, or ddgame bincode.
    if let Ok(bytes) = std::fs::read(dir.join("out")) {
        let json = serde_json::from_slice::<serde_json::Value>(&bytes).is_ok();
        assert!(
            json || bytes.starts_with(ddgame_cli::output::MAGIC),
            "a torn output"
        );
    }
});
