//! The `generalist` command.
#![forbid(unsafe_code)]
use std::process::ExitCode;

fn main() -> ExitCode {
    let interrupt = match experiment::Interrupt::from_signals() {
        Ok(i) => i,
        Err(e) => {
            generalist_cli::streams::note(format_args!("error: {e}\n"));
            return ExitCode::FAILURE;
        }
    };
    match generalist_cli::run_with(std::env::args_os(), interrupt) {
        Ok(ending) => ExitCode::from(ending.code()),
        Err(e) => {
            let text = generalist_cli::streams::message(&e);
            generalist_cli::streams::note(format_args!("error: {text}\n"));
            if e.downcast_ref::<generalist_cli::Usage>().is_some() {
                ExitCode::from(generalist_cli::EXIT_USAGE)
            } else {
                ExitCode::FAILURE
            }
        }
    }
}
