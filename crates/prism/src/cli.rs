//! Command-line arguments.

use clap::{Args as ClapArgs, Parser, Subcommand};
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "prism",
    version,
    about = "A Whitted ray tracer for course .ray scenes, NFF, OBJ and PLY"
)]
pub struct Args {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
    /// Load scene files, print their diagnostics and one summary line each.
    Check(CheckArgs),
    /// Describe a scene: dialect, counts, bounding box, camera, files, memory.
    Info(InfoArgs),
}

#[derive(ClapArgs)]
pub struct CheckArgs {
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Treat warnings as errors.
    #[arg(long)]
    pub strict: bool,
}

#[derive(ClapArgs)]
pub struct InfoArgs {
    pub file: PathBuf,
    /// Treat warnings as errors.
    #[arg(long)]
    pub strict: bool,
}
