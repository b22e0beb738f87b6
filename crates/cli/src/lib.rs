//! `generalist_cli`: the `generalist` command — evolve controllers into a run directory,
//! evaluate saved controllers on morphology sets, roll out single episodes, list grids, print
//! generated models, and build reports.
#![warn(missing_docs)]

mod args;
mod config;
mod evaluate;
mod evaluator;
mod evolve;
mod files;
mod rollout;

use std::ffi::OsString;

use anyhow::Result;
use clap::Parser;

pub use config::ExperimentConfig;
pub use evaluator::ParallelEvaluator;
pub use rollout::model_xml;

/// Run the command line `args` (the first item is the program name).
///
/// # Errors
/// Whatever the command reports; the message names the problem.
pub fn run<I, T>(args: I) -> Result<()>
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = match args::Cli::try_parse_from(args) {
        Ok(cli) => cli,
        Err(e) if e.use_stderr() => {
            return Err(anyhow::anyhow!("{}", e.render().to_string().trim_end()))
        }
        Err(e) => {
            // --help and --version
            print!("{}", e.render());
            return Ok(());
        }
    };
    match cli.command {
        args::Command::Evolve(a) => evolve::evolve(*a),
        args::Command::Evaluate(a) => evaluate::evaluate(a),
        args::Command::Rollout(a) => rollout::rollout(a),
        args::Command::Grid(a) => rollout::grid(a),
        args::Command::Model(a) => rollout::model(a),
        args::Command::Report(a) => evaluate::report(a),
    }
}
