//! `ddgame`: see the `ddgame_cli` library for the commands.

use std::process::ExitCode;

use clap::Parser;
use ddgame_cli::commands::{self, Cli};

fn main() -> ExitCode {
    tune_allocator();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let format = cli.error_format();
    match commands::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            ddgame_cli::error::report(&e, format);
            ExitCode::from(e.exit_code())
        }
    }
}

/// glibc's malloc gives every block above 128 KiB (then above a threshold that grows with the
/// blocks freed) a fresh `mmap` and unmaps it on free, so that each new matrix pays a page fault
/// per 4 KiB page (2–5 µs on the machine of docs/benchmarks.md), hundreds per command. Blocks up
/// to 32 MiB (glibc's largest threshold) now come from the heap, and freed memory is kept for
/// the next ones rather than returned at once; larger blocks are mapped and unmapped as before.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn tune_allocator() {
    // SAFETY: mallopt only sets malloc's parameters, and no other thread exists yet.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, 256 << 20);
    }
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn tune_allocator() {}
