//! `prism`: a thin command line over prism-core.
//!
//! Exit status: 0 success, 2 bad input (the scene, an option, an output
//! that cannot be written to), 1 internal failure (an I/O error writing
//! output, or a bug), 3 `prism diff`: the images differ, 130/143 stopped by
//! SIGINT/SIGTERM, 141 standard output closed early (`| head`).

mod check;
mod cli;
mod diff;
mod explain;
mod grade;
mod info;
mod render;
mod signals;
mod stdio;
mod view_args;
mod write;

use clap::Parser;
use std::process::ExitCode;
use stdio::errln;

/// How a command failed.
pub enum Failure {
    /// The input was bad; the diagnostics were already printed.
    BadInput,
    /// Something else went wrong (message to print).
    Internal(String),
    /// `prism diff`: the images differ (the report was printed).
    Differ,
    /// Standard output was closed by its reader; nothing more to say.
    BrokenPipe,
}

fn main() -> ExitCode {
    let args = cli::Args::parse();
    std::panic::set_hook(Box::new(|info| {
        errln!("prism: internal error (this is a bug, please report it): {info}");
    }));
    let outcome = std::panic::catch_unwind(|| run(args));
    match outcome {
        Ok(Ok(())) => ExitCode::SUCCESS,
        Ok(Err(Failure::BadInput)) => ExitCode::from(2),
        Ok(Err(Failure::Differ)) => ExitCode::from(3),
        Ok(Err(Failure::Internal(msg))) => {
            errln!("prism: error: {msg}");
            ExitCode::from(1)
        }
        Ok(Err(Failure::BrokenPipe)) => ExitCode::from(141),
        Err(_) => ExitCode::from(1),
    }
}

fn run(args: cli::Args) -> Result<(), Failure> {
    match args.command {
        cli::Command::Check(a) => check::run(&a),
        cli::Command::Info(a) => info::run(&a),
        cli::Command::Render(a) => render::run(&a),
        cli::Command::Explain(a) => explain::run(&a),
        cli::Command::Diff(a) => diff::run(&a),
        cli::Command::Grade(a) => grade::run(&a),
    }
}
