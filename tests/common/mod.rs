//! Helpers shared by the end-to-end tests.
#![allow(dead_code)]
use std::fs;
use std::path::Path;

/// Run the `generalist` command in process; the error is the message a user would see.
pub fn generalist(args: &[&str]) -> Result<(), String> {
    let mut full = vec!["generalist"];
    full.extend_from_slice(args);
    match generalist_cli::run(full) {
        Ok(generalist_cli::Exit::Done) => Ok(()),
        Ok(other) => Err(format!("ended with {other:?}")),
        Err(e) => Err(format!("{e:#}")),
    }
}

/// Read a file, naming it when that fails.
pub fn read(p: impl AsRef<Path>) -> String {
    let p = p.as_ref();
    fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// A run's manifest, typed.
pub fn manifest(run: &Path) -> runfmt::Manifest<experiment::ExperimentConfig> {
    runfmt::Manifest::read(run).unwrap_or_else(|e| panic!("{e}"))
}

/// A run's ensemble (`clusters.json` with its controllers), typed.
pub fn ensemble(run: &Path) -> runfmt::Ensemble {
    runfmt::ClustersFile::read_ensemble(run).unwrap_or_else(|e| panic!("{e}"))
}

/// `generations.csv` without its wall-time column (the only one that is not reproducible).
pub fn generations_without_wall(run: &Path) -> String {
    read(run.join("generations.csv"))
        .lines()
        .map(|l| l.rsplit_once(',').map_or(l, |(head, _)| head).to_string())
        .collect::<Vec<_>>()
        .join("\n")
}
