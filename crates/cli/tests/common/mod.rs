//! Helpers shared by the command's fault-injection tests.
#![allow(dead_code)]
use std::path::Path;

/// The text of `path`; a missing or unreadable file fails the test naming it.
pub fn read(path: impl AsRef<Path>) -> String {
    let path = path.as_ref();
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Run `generalist ARGS` in process; the error as a user would read it.
pub fn gen(args: &[&str]) -> Result<(), String> {
    let mut full = vec!["generalist"];
    full.extend_from_slice(args);
    generalist_cli::run(full)
        .map(|_| ())
        .map_err(|e| format!("{e:#}"))
}

/// Plan a one-run-per-size CartPole study of the set-size series at `sizes` (e.g. "1,4") in
/// `dir`, scored on the default set only.
pub fn plan_sizes(dir: &Path, sizes: &str) {
    gen(&[
        "study",
        "plan",
        "cartpole",
        "--runs",
        "1",
        "--sizes",
        sizes,
        "--only",
        "sizes",
        "--evaluate",
        "default",
        "--out",
        dir.to_str().unwrap(),
    ])
    .unwrap();
}
