//! `jointly`: load, check and run coupled-joint robot models from the
//! command line.
//!
//! Exit codes: 0 done (every solve converged), 1 error (one line
//! `jointly: <message>` on stderr naming the file, line or item), 2 usage
//! error (a bad argument, in clap's style `error: …`), 3 some solve did not
//! converge (`solve`, `track`, `compare`, `reproduce`, `bench`; `--allow-failures`
//! gives 0). Never a panic, also when stdout or stderr cannot be written.
//!
//! One file per subcommand: `check.rs`, `fk.rs`, `solve.rs`, `track.rs`,
//! `compare.rs`, `reproduce.rs`, `bench.rs`, `view.rs`; the arguments and their bounds
//! in `args.rs`; the error type, the standard streams and the number
//! formats in `report.rs`; the progress bar in `progress.rs`; what `track`
//! and `compare` say about points that did not converge in `summary.rs`.
#![forbid(unsafe_code)]

mod args;
mod bench;
mod check;
mod compare;
mod fk;
mod progress;
mod report;
mod reproduce;
mod solve;
mod summary;
mod track;
mod view;

use std::process::ExitCode;

use clap::Parser;

use args::{Cli, Command};
use report::{CliError, Outcome, eprint_line};

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // Help and version go to stdout (exit 0), usage errors to
            // stderr (exit 2); a failed write is not a panic, and help
            // lost to a closed stdout is an error.
            if !e.use_stderr() && report::stdout_was_closed() {
                eprint_line("jointly: cannot write the output: standard output is closed");
                return ExitCode::from(1);
            }
            let _ = e.print();
            return ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2));
        }
    };
    match run(&cli) {
        Ok(Outcome::Done) => ExitCode::SUCCESS,
        Ok(Outcome::NotConverged) => {
            if allow_failures(&cli) {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(3)
            }
        }
        Err(e @ CliError::Usage(_)) => {
            eprint_line(&format!(
                "error: {e}\n\nFor more information, try '--help'."
            ));
            ExitCode::from(e.exit_code())
        }
        Err(e) => {
            eprint_line(&format!("jointly: {e}"));
            ExitCode::from(e.exit_code())
        }
    }
}

/// `--allow-failures` of the subcommands that have it.
fn allow_failures(cli: &Cli) -> bool {
    match &cli.command {
        Command::Solve(a) => a.allow_failures,
        Command::Track(a) => a.allow_failures,
        Command::Compare(a) => a.allow_failures,
        Command::Reproduce(a) => a.allow_failures,
        Command::Bench(a) => a.allow_failures,
        Command::Check(_) | Command::Fk(_) | Command::View(_) => false,
    }
}

/// Dispatches to the subcommand (add new subcommands here, one file each).
fn run(cli: &Cli) -> Result<Outcome, CliError> {
    match &cli.command {
        Command::Check(a) => check::run(a),
        Command::Fk(a) => fk::run(a),
        Command::Solve(a) => solve::run(a),
        Command::Track(a) => track::run(a),
        Command::Compare(a) => compare::run(a),
        Command::Reproduce(a) => reproduce::run(a),
        Command::Bench(a) => bench::run(a),
        Command::View(a) => view::run(a),
    }
}
