//! The build script's facts (`build_facts.rs`, run by `build.rs`) on a repository of the
//! test's own: an edit to a tracked file makes the tree dirty and is among the files that run
//! the script again; a commit makes it clean.
#[path = "../build_facts.rs"]
mod build_facts;

use std::path::Path;
use std::process::Command;

fn git(dir: &Path, args: &[&str]) {
    let out = Command::new("git")
        .arg("-C")
        .arg(dir)
        .args(["-c", "user.name=t", "-c", "user.email=t@example.org"])
        .args([
            "-c",
            "commit.gpgsign=false",
            "-c",
            "init.defaultBranch=main",
        ])
        .args(args)
        .output()
        .expect("git runs");
    assert!(out.status.success(), "git {args:?}: {out:?}");
}

#[test]
fn an_edited_tracked_file_makes_the_build_dirty_and_reruns_the_script() {
    let tmp = tempfile::tempdir().unwrap();
    let repo = tmp.path().canonicalize().unwrap();
    git(&repo, &["init", "-q"]);
    std::fs::write(repo.join("lib.rs"), "fn a() {}\n").unwrap();
    git(&repo, &["add", "lib.rs"]);
    git(&repo, &["commit", "-q", "-m", "one"]);
    std::fs::create_dir(repo.join("sub")).unwrap();

    let clean = build_facts::facts(&repo.join("sub"));
    assert!(!clean.git.is_empty() && clean.git != "unknown", "{clean:?}");
    assert!(!clean.git.ends_with("-dirty"), "{clean:?}");
    let watched = |f: &build_facts::Facts, p: &Path| {
        f.rerun_if_changed
            .iter()
            .any(|w| w.canonicalize().ok().as_deref() == Some(p))
    };
    // Cargo runs the script again when the tracked file, HEAD, the index or the branch moves.
    for p in ["lib.rs", ".git/HEAD", ".git/index", ".git/refs/heads/main"] {
        assert!(watched(&clean, &repo.join(p)), "{p} not watched: {clean:?}");
    }

    // An untracked file leaves the tree clean; an edit to a tracked one makes it dirty.
    std::fs::write(repo.join("notes.txt"), "scratch\n").unwrap();
    assert_eq!(build_facts::facts(&repo).git, clean.git);
    std::fs::write(repo.join("lib.rs"), "fn a() { b() }\n").unwrap();
    let dirty = build_facts::facts(&repo);
    assert_eq!(dirty.git, format!("{}-dirty", clean.git), "{dirty:?}");

    // Committed: clean again, at the new revision.
    git(&repo, &["commit", "-q", "-am", "two"]);
    let again = build_facts::facts(&repo);
    assert!(!again.git.ends_with("-dirty"), "{again:?}");
    assert_ne!(again.git, clean.git);
}

/// The library records what the script computes now: the build ran again for every edit to a
/// tracked file since the last build (this test was built after them). The crate is built from
/// its git checkout, so that is a revision — `unknown` on both sides would compare equal and
/// prove nothing — and it is the commit git itself says `HEAD` is.
#[test]
fn the_library_records_the_worktree_as_it_is() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let now = build_facts::facts(dir);
    let recorded = experiment::versions().git;
    assert_eq!(recorded, now.git);
    assert!(
        !recorded.is_empty() && recorded != "unknown",
        "the build recorded no revision: {recorded:?}"
    );
    let out = Command::new("git")
        .arg("-C")
        .arg(dir)
        .args(["rev-parse", "HEAD"])
        .output()
        .expect("git runs");
    assert!(out.status.success(), "git rev-parse HEAD: {out:?}");
    let head = String::from_utf8(out.stdout).unwrap();
    // `git describe --always --abbrev=12`: the abbreviated hash alone, or `TAG-N-gHASH`.
    let described = recorded.strip_suffix("-dirty").unwrap_or(&recorded);
    let hash = described.rsplit_once("-g").map_or(described, |(_, h)| h);
    assert!(
        hash.len() >= 12 && head.trim().starts_with(hash),
        "recorded {recorded:?}, HEAD is {}",
        head.trim()
    );
    // The toolchain and profile the script read are real ones too.
    let v = experiment::versions();
    assert!(v.rustc.starts_with("rustc 1."), "{v:?}");
    assert!(["debug", "release"].contains(&v.profile.as_str()), "{v:?}");
}
