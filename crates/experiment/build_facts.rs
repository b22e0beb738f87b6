//! The build facts a run manifest records (git revision, toolchain, profile), computed by
//! `build.rs`. Kept in its own file so that the crate's tests run the same logic on a
//! repository of their own.
//!
//! A revision is only as good as the moment the build script last ran, so the script tells
//! cargo to run it again whenever the answer could change: when `HEAD`, the branch it points
//! at or the index move, and when any tracked file of the worktree is edited. An edited tree
//! is then recorded as `<revision>-dirty`, never as the clean revision it started from.
use std::path::{Path, PathBuf};
use std::process::Command;

/// What the build script found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Facts {
    /// `git describe --always --dirty --abbrev=12` of the worktree, or `unknown` outside one.
    pub git: String,
    /// Files whose change must run the build script again.
    pub rerun_if_changed: Vec<PathBuf>,
}

/// The trimmed standard output of a command that succeeded with some output.
pub fn output(cmd: &mut Command) -> Option<String> {
    let out = cmd.output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
        .filter(|s| !s.is_empty())
}

fn git(dir: &Path, args: &[&str]) -> Option<String> {
    // No optional locks: reading the state must not rewrite the index (whose change would run
    // the build script once more).
    output(
        Command::new("git")
            .arg("--no-optional-locks")
            .arg("-C")
            .arg(dir)
            .args(args),
    )
}

/// The facts of the git worktree holding `dir` (the crate's manifest directory).
pub fn facts(dir: &Path) -> Facts {
    let Some(top) = git(dir, &["rev-parse", "--show-toplevel"]).map(PathBuf::from) else {
        return Facts {
            git: "unknown".into(),
            rerun_if_changed: Vec::new(),
        };
    };
    let revision = git(&top, &["describe", "--always", "--abbrev=12"]);
    // Dirty: a tracked file differs from HEAD, in the index or in the worktree (untracked
    // files do not count, as for `git describe --dirty`). `--porcelain` prints nothing for a
    // clean tree, which `output` reads as `None`.
    let status = Command::new("git")
        .arg("--no-optional-locks")
        .arg("-C")
        .arg(&top)
        .args(["status", "--porcelain", "--untracked-files=no"])
        .output()
        .ok()
        .filter(|o| o.status.success());
    let describe = match (revision, status) {
        (Some(r), Some(s)) if s.stdout.iter().any(|c| !c.is_ascii_whitespace()) => {
            format!("{r}-dirty")
        }
        (Some(r), Some(_)) => r,
        _ => "unknown".into(),
    };
    let mut rerun = Vec::new();
    // HEAD and the index of this worktree (`.git` is a file in a linked worktree), the branch
    // HEAD points at, and packed refs (a branch moved by `git pack-refs`).
    // (Only files that exist: cargo runs the script every time for a missing one.)
    if let Some(d) = git(&top, &["rev-parse", "--git-dir"]) {
        let d = top.join(d);
        rerun.extend(
            [d.join("HEAD"), d.join("index")]
                .into_iter()
                .filter(|p| p.is_file()),
        );
    }
    if let Some(common) = git(&top, &["rev-parse", "--git-common-dir"]) {
        let common = top.join(common);
        let branch = git(&top, &["symbolic-ref", "-q", "HEAD"]).map(|b| common.join(b));
        rerun.extend(
            branch
                .into_iter()
                .chain([common.join("packed-refs")])
                .filter(|p| p.is_file()),
        );
    }
    // Every tracked file: an edit to any of them makes the tree dirty. (A tracked file deleted
    // from the worktree stays listed until the deletion is committed: the script runs on every
    // build meanwhile, and the tree is recorded dirty.)
    if let Some(files) = git(&top, &["ls-files", "-z"]) {
        rerun.extend(
            files
                .split('\0')
                .filter(|f| !f.is_empty())
                .map(|f| top.join(f)),
        );
    }
    Facts {
        git: describe,
        rerun_if_changed: rerun,
    }
}
