//! The run directory's layout, and the rule that paths read from run files stay inside it.

use std::path::{Component, Path, PathBuf};

use morph::SetKind;

use crate::Error;

/// `manifest.json`.
pub const MANIFEST: &str = "manifest.json";
/// `generations.csv`.
pub const GENERATIONS: &str = "generations.csv";
/// `clusters.json`.
pub const CLUSTERS: &str = "clusters.json";
/// `checkpoint.bin`.
pub const CHECKPOINT: &str = "checkpoint.bin";
/// The checkpoint of format-1 runs (JSON), recognised to say what it is.
pub const OLD_CHECKPOINT: &str = "checkpoint.json";
/// The lock file.
pub const LOCK: &str = ".lock";
/// `controllers/`.
pub const CONTROLLERS: &str = "controllers";
/// `eval/`.
pub const EVAL: &str = "eval";
/// `eval/provisional/`: evaluations of a run that has not finished.
pub const PROVISIONAL_EVAL: &str = "eval/provisional";
/// `study.json` of a study directory.
pub const STUDY: &str = "study.json";

/// `controllers/cluster-K.json`, relative to the run directory.
pub fn controller(k: usize) -> String {
    format!("{CONTROLLERS}/cluster-{k}.json")
}

/// `eval/SET.csv` (or under `eval/provisional/`), relative to the run directory.
pub fn eval(set: SetKind, provisional: bool) -> String {
    let dir = if provisional { PROVISIONAL_EVAL } else { EVAL };
    format!("{dir}/{set}.csv")
}

/// `eval/SET-scores.csv` (or under `eval/provisional/`), relative to the run directory.
pub fn scores(set: SetKind, provisional: bool) -> String {
    let dir = if provisional { PROVISIONAL_EVAL } else { EVAL };
    format!("{dir}/{set}-scores.csv")
}

/// Whether `name` may name a body set's files (`eval/bodies-NAME…`): 1 to 64 ASCII letters,
/// digits, `-` or `_`.
pub fn is_body_set_name(name: &str) -> bool {
    !name.is_empty()
        && name.len() <= 64
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
}

/// `eval/bodies-NAME-scores.csv` (or under `eval/provisional/`): the ensemble's scores on a
/// body set, relative to the run directory.
pub fn body_scores(name: &str, provisional: bool) -> String {
    let dir = if provisional { PROVISIONAL_EVAL } else { EVAL };
    format!("{dir}/bodies-{name}-scores.csv")
}

/// `eval/bodies-NAME.csv` (or under `eval/provisional/`): every controller on every body.
pub fn body_eval(name: &str, provisional: bool) -> String {
    let dir = if provisional { PROVISIONAL_EVAL } else { EVAL };
    format!("{dir}/bodies-{name}.csv")
}

/// `eval/bodies-NAME.json` (or under `eval/provisional/`): the set's task, space and source.
pub fn body_about(name: &str, provisional: bool) -> String {
    let dir = if provisional { PROVISIONAL_EVAL } else { EVAL };
    format!("{dir}/bodies-{name}.json")
}

/// `run/rel` for a relative path read from a run file, refusing anything that could leave the
/// run directory: absolute paths, `..`, prefixes, and (after resolving symbolic links) targets
/// outside it.
///
/// # Errors
/// [`Error::Invalid`] naming `file` (where the path was read) and the path.
pub fn inside(run: &Path, rel: &str, file: &Path) -> Result<PathBuf, Error> {
    let p = Path::new(rel);
    let plain = !rel.is_empty() && p.components().all(|c| matches!(c, Component::Normal(_)));
    if !plain {
        return Err(Error::invalid(
            file,
            format!("path `{rel}` is not a plain relative path inside the run directory"),
        ));
    }
    let joined = run.join(p);
    if let (Ok(root), Ok(target)) = (run.canonicalize(), joined.canonicalize()) {
        if !target.starts_with(&root) {
            return Err(Error::invalid(
                file,
                format!("path `{rel}` leads outside the run directory"),
            ));
        }
    }
    Ok(joined)
}

/// Most entries [`refuse_links`] looks at in a run directory (its files, `controllers/`,
/// `eval/`, and below): a run holds a few per cluster and per set scored.
pub const MAX_RUN_ENTRIES: usize = 1_000_000;

/// Refuse a run directory that holds a symbolic link anywhere below it (its files,
/// `controllers/`, `eval/`, `eval/provisional/`, whatever else is in it, at most four levels
/// down): a run is read only from its own regular files, never through a link to another
/// run's files or to a file outside it. The directory `run` itself may be reached through a
/// link.
///
/// # Errors
/// [`Error::Invalid`] naming the link and saying to replace it with the file; [`Error::Io`]
/// when a directory cannot be listed; [`Error::Invalid`] for more than [`MAX_RUN_ENTRIES`].
pub fn refuse_links(run: &Path) -> Result<(), Error> {
    let mut stack = vec![(run.to_path_buf(), 0usize)];
    let mut seen = 0usize;
    while let Some((dir, depth)) = stack.pop() {
        let entries = match std::fs::read_dir(&dir) {
            Ok(e) => e,
            Err(e) if depth == 0 && e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
            Err(e) => return Err(Error::io(&dir, e)),
        };
        for e in entries {
            let e = e.map_err(|e| Error::io(&dir, e))?;
            seen += 1;
            if seen > MAX_RUN_ENTRIES {
                return Err(Error::invalid(
                    run,
                    format!(
                        "holds more than {MAX_RUN_ENTRIES} files: not a run directory (a run \
                         holds a few files per cluster and per set scored)"
                    ),
                ));
            }
            let Ok(t) = e.file_type() else { continue };
            if t.is_symlink() {
                return Err(Error::invalid(
                    e.path(),
                    format!(
                        "is a symbolic link inside the run directory {}: a run is read only \
                         from its own regular files; replace the link with the file it points \
                         to, or remove it",
                        run.display()
                    ),
                ));
            }
            if t.is_dir() && depth < 4 {
                stack.push((e.path(), depth + 1));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_plain_relative_paths_are_followed() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join(CLUSTERS);
        assert!(inside(dir.path(), "controllers/cluster-0.json", &f).is_ok());
        for bad in [
            "../../../etc/passwd",
            "/etc/passwd",
            "",
            "a/../../b",
            "./x/../..",
        ] {
            assert!(inside(dir.path(), bad, &f).is_err(), "{bad}");
        }
        // A symbolic link that points out of the run directory.
        std::os::unix::fs::symlink("/etc", dir.path().join("out")).unwrap();
        assert!(inside(dir.path(), "out/passwd", &f).is_err());
    }
}
