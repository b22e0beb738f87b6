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
/// Tests compare two of these; so that two logs that hold nothing never compare equal, the log
/// must hold generations `1..=n` (n ≥ 1), each row with every column of the header.
pub fn generations_without_wall(run: &Path) -> String {
    let text = read(run.join("generations.csv"));
    let mut lines = text.lines();
    let header = lines.next().unwrap_or_default();
    assert!(
        header.starts_with("generation,") && header.ends_with(",wall_ms"),
        "{}: generations.csv header {header:?}",
        run.display()
    );
    let width = header.split(',').count();
    let mut rows = 0;
    for (k, line) in lines.enumerate() {
        let fields: Vec<&str> = line.split(',').collect();
        assert_eq!(
            (fields.len(), fields[0]),
            (width, (k + 1).to_string().as_str()),
            "{}: row {} of generations.csv is {line:?}",
            run.display(),
            k + 1
        );
        rows += 1;
    }
    assert!(rows > 0, "{}: generations.csv has no rows", run.display());
    text.lines()
        .map(|l| l.rsplit_once(',').map_or(l, |(head, _)| head).to_string())
        .collect::<Vec<_>>()
        .join("\n")
}
