//! `jointly`: load, check and run coupled-joint robot models from the
//! command line.
//!
//! Every error is printed as ONE line `jointly: <message>` on stderr with
//! exit code 1; usage errors are clap's (exit code 2). One file per
//! subcommand: `check.rs`, `fk.rs`, `solve.rs`, `track.rs`, `compare.rs`,
//! `reproduce.rs`; shared arguments in `args.rs`, printing
//! helpers in `report.rs`.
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
mod track;
mod view;

use std::process::ExitCode;

use clap::Parser;

use args::{Cli, Command};
use report::CliError;

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("jointly: {e}");
            ExitCode::from(1)
        }
    }
}

/// Dispatches to the subcommand (add new subcommands here, one file each).
fn run(cli: &Cli) -> Result<(), CliError> {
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
