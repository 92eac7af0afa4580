//! `ddgame`: feedback Nash equilibria of LQ games with unknown dynamics, from offline data.
//!
//! The top of ddgame's data flow: reads a problem file (`ddgame-game`), runs the data layer
//! (`ddgame-hankel`), Algorithm 1 (`ddgame-backward`), the oracle (`ddgame-oracle`) and
//! Algorithm 2 (`ddgame-horizon`), and prints one JSON document per command (interface.md).
//! Bad input exits with status 2, numerical failure with status 1, each with a message on
//! stderr that names the field or argument.

mod commands;
mod error;
mod output;
mod plot;

use std::process::ExitCode;

use clap::Parser;

use crate::commands::Cli;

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
