//! `ddgame`: see the `ddgame_cli` library for the commands.

use std::process::ExitCode;

use clap::Parser;
use ddgame_cli::commands::{self, Cli};

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let (format, quiet) = (cli.error_format(), cli.quiet);
    match commands::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            e.report(format, quiet);
            ExitCode::from(e.exit_code())
        }
    }
}
