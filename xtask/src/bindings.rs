//! `cargo xtask bindings`: regenerate mujoco-sys's committed MuJoCo bindings from the installed
//! headers, or with `--check` fail if the committed file differs from what they give.
//!
//! Both build mujoco-sys with its `bindgen` feature (`cargo check`), whose build script writes
//! the regenerated file into its `OUT_DIR`; the bindgen options live there alone. bindgen needs
//! libclang (and formats with rustfmt), which the default build no longer needs: `cargo xtask
//! bindings` installs `libclang-dev` when libclang is missing, `--check` only says so.
use std::ffi::OsStr;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use anyhow::{anyhow, bail, Context, Result};

use crate::{cargo, deps, root};

/// The committed bindings, relative to the workspace root.
pub const COMMITTED: &str = "crates/mujoco-sys/src/bindings.rs";

/// `cargo xtask bindings`.
#[derive(Debug, clap::Args)]
pub struct BindingsArgs {
    /// Compare instead of writing: regenerate into the build directory and fail, with a summary
    /// of the difference, if the committed file differs. Installs nothing.
    #[arg(long)]
    check: bool,
}

pub fn main(a: BindingsArgs) -> Result<()> {
    if a.check {
        check()
    } else {
        write()
    }
}

/// Regenerate the bindings and write them over the committed file.
fn write() -> Result<()> {
    deps::ensure_packages(&["libmujoco-dev"], "MuJoCo 2.2.2's headers are")?;
    if let Err(why) = find_libclang() {
        eprintln!("note: {why}: bindgen needs it, installing libclang-dev");
        deps::ensure_packages(&["libclang-dev"], "libclang (bindgen's C parser) is")?;
        find_libclang().map_err(|why| {
            anyhow!("{why}, even after installing libclang-dev: set LIBCLANG_PATH to the directory holding libclang.so")
        })?;
    }
    let fresh = read(&regenerate()?)?;
    let path = root().join(COMMITTED);
    let old = fs::read_to_string(&path).unwrap_or_default();
    match difference(&old, &fresh) {
        None => eprintln!("== {COMMITTED}: unchanged"),
        Some(_) if old.is_empty() => {
            fs::write(&path, &fresh).with_context(|| format!("write {}", path.display()))?;
            eprintln!(
                "== {COMMITTED}: written ({} lines); commit it",
                fresh.lines().count()
            );
        }
        Some(summary) => {
            fs::write(&path, &fresh).with_context(|| format!("write {}", path.display()))?;
            eprintln!(
                "== {COMMITTED}: rewritten ({summary}); review with `git diff {COMMITTED}` and commit it"
            );
        }
    }
    Ok(())
}

/// Regenerate the bindings into the build directory and fail if the committed file differs.
///
/// # Errors
/// No libclang (saying so), a failed bindgen build, or a difference (with its summary).
pub fn check() -> Result<()> {
    if let Err(why) = find_libclang() {
        bail!(
            "cannot check the committed MuJoCo bindings: {why}. bindgen needs libclang: \
             `apt-get install libclang-dev` (or run `cargo xtask bindings` as root, which \
             installs it and rewrites the file), or set LIBCLANG_PATH to the directory holding it"
        );
    }
    let fresh_path = regenerate()?;
    let fresh = read(&fresh_path)?;
    let committed = read(&root().join(COMMITTED))?;
    match difference(&committed, &fresh) {
        None => {
            eprintln!("== {COMMITTED} matches the bindings bindgen generates from the installed headers");
            Ok(())
        }
        Some(summary) => bail!(
            "{COMMITTED} differs from the bindings bindgen generates from the installed MuJoCo \
             headers: {summary}.\n\
             The regenerated file is {fresh}; all of the difference: `diff -u {COMMITTED} {fresh}`.\n\
             If the headers or build.rs's bindgen options changed on purpose, run `cargo xtask \
             bindings` and commit the result; if the committed file was edited by hand, restore it \
             (`git checkout {COMMITTED}`); otherwise another bindgen, libclang or rustfmt version made it.",
            fresh = fresh_path.display()
        ),
    }
}

fn read(path: &Path) -> Result<String> {
    fs::read_to_string(path).with_context(|| format!("read {}", path.display()))
}

/// Build mujoco-sys with its `bindgen` feature and return the bindings its build script wrote.
fn regenerate() -> Result<PathBuf> {
    let args = [
        "check",
        "-p",
        "mujoco-sys",
        "--features",
        "mujoco-sys/bindgen",
        "--message-format=json-render-diagnostics",
    ];
    eprintln!(
        "== regenerating the MuJoCo bindings: cargo {}",
        args.join(" ")
    );
    let out = cargo()
        .args(args)
        .current_dir(root())
        .stderr(Stdio::inherit())
        .output()
        .context("cannot start cargo")?;
    if !out.status.success() {
        bail!(
            "building mujoco-sys with bindgen failed ({}): its error is above",
            out.status
        );
    }
    let out_dir = String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter(|m| m["reason"] == "build-script-executed")
        .filter_map(|m| m["out_dir"].as_str().map(PathBuf::from))
        // target/<profile>/build/mujoco-sys-<hash>/out
        .find(|d| {
            d.parent()
                .and_then(Path::file_name)
                .and_then(OsStr::to_str)
                .is_some_and(|n| n.starts_with("mujoco-sys-"))
        })
        .context("cargo reported no build-script run of mujoco-sys")?;
    let file = out_dir.join("bindings.rs");
    if !file.is_file() {
        bail!(
            "mujoco-sys's build script wrote no {}: is its `bindgen` feature wired to the generator?",
            file.display()
        );
    }
    Ok(file)
}

/// Whether `name` is a libclang shared library's file name, as clang-sys looks for them
/// (`libclang.so`, `libclang-14.so`, `libclang.so.1`, `libclang-14.so.1`; not libclang-cpp).
fn is_libclang(name: &str) -> bool {
    let versioned = name.strip_prefix("libclang-").is_some_and(|rest| {
        !rest.starts_with("cpp") && (rest.ends_with(".so") || rest.contains(".so."))
    });
    name == "libclang.so" || name.starts_with("libclang.so.") || versioned
}

/// A libclang in `dir` or (down to `depth` levels) below it.
fn search(dir: &Path, depth: usize) -> Option<PathBuf> {
    let mut entries: Vec<PathBuf> = fs::read_dir(dir)
        .ok()?
        .flatten()
        .map(|e| e.path())
        .collect();
    entries.sort();
    let found = entries.iter().find(|p| {
        p.is_file()
            && p.file_name()
                .and_then(OsStr::to_str)
                .is_some_and(is_libclang)
    });
    if let Some(f) = found {
        return Some(f.clone());
    }
    if depth == 0 {
        return None;
    }
    entries
        .iter()
        .filter(|p| p.is_dir())
        .find_map(|p| search(p, depth - 1))
}

/// Where bindgen would load libclang from, looked for as clang-sys does at run time: only
/// `libclang_path` (the value of `LIBCLANG_PATH`, a file or a directory) when it is set, else
/// `dirs` and, two levels down, the system library directories.
fn find_libclang_in(libclang_path: Option<&OsStr>, dirs: &[PathBuf]) -> Result<PathBuf, String> {
    if let Some(p) = libclang_path.map(Path::new) {
        let named = p
            .file_name()
            .and_then(OsStr::to_str)
            .is_some_and(is_libclang);
        if p.is_file() && named {
            return Ok(p.to_path_buf());
        }
        return search(p, 0).ok_or_else(|| {
            format!(
                "libclang is not installed where LIBCLANG_PATH={} points (no libclang.so, \
                 libclang-N.so or libclang.so.N there)",
                p.display()
            )
        });
    }
    if let Some(f) = dirs.iter().find_map(|d| search(d, 0)) {
        return Ok(f);
    }
    let mut system = Vec::new();
    for base in ["/usr", "/usr/local"] {
        let Ok(entries) = fs::read_dir(base) else {
            continue;
        };
        let mut found: Vec<PathBuf> = entries
            .flatten()
            .map(|e| e.path())
            .filter(|p| {
                p.file_name().and_then(OsStr::to_str).is_some_and(|n| {
                    n.starts_with("lib") || (base == "/usr/local" && n.starts_with("llvm"))
                })
            })
            .collect();
        found.sort();
        system.extend(found);
    }
    system.iter().find_map(|d| search(d, 2)).ok_or_else(|| {
        "libclang is not installed (no libclang shared library under llvm-config's prefix, \
             LD_LIBRARY_PATH, /usr/lib* or /usr/local/lib*)"
            .to_string()
    })
}

/// Where bindgen would load libclang from on this machine, or why it could not (a sentence
/// fragment naming what was searched).
pub fn find_libclang() -> Result<PathBuf, String> {
    let mut dirs = Vec::new();
    if let Ok(out) = Command::new("llvm-config").arg("--prefix").output() {
        if let Some(prefix) = String::from_utf8_lossy(&out.stdout).lines().next() {
            for sub in ["bin", "lib", "lib64"] {
                dirs.push(Path::new(prefix.trim()).join(sub));
            }
        }
    }
    for var in ["LD_LIBRARY_PATH", "LIBRARY_PATH"] {
        if let Some(v) = std::env::var_os(var) {
            dirs.extend(std::env::split_paths(&v));
        }
    }
    find_libclang_in(std::env::var_os("LIBCLANG_PATH").as_deref(), &dirs)
}

/// `None` if `committed` and `fresh` are the same text, else a summary of where they differ:
/// each file's line count, the lines between their common beginning and common end on each
/// side, and the first of those lines.
fn difference(committed: &str, fresh: &str) -> Option<String> {
    if committed == fresh {
        return None;
    }
    let a: Vec<&str> = committed.lines().collect();
    let b: Vec<&str> = fresh.lines().collect();
    let prefix = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let max_suffix = a.len().min(b.len()) - prefix;
    let suffix = a
        .iter()
        .rev()
        .zip(b.iter().rev())
        .take(max_suffix)
        .take_while(|(x, y)| x == y)
        .count();
    let (ra, rb) = (&a[prefix..a.len() - suffix], &b[prefix..b.len() - suffix]);
    let mut s = format!(
        "the committed file has {} lines, the regenerated one {}",
        a.len(),
        b.len()
    );
    if ra.is_empty() && rb.is_empty() {
        s.push_str("; their lines are the same, they differ in line endings or the final newline");
        return Some(s);
    }
    s.push_str(&format!(
        "; they differ in {} of the committed file against {} of the regenerated one",
        span(prefix, ra.len()),
        span(prefix, rb.len())
    ));
    let first = |r: &[&str]| {
        r.first()
            .map_or("(nothing)".to_string(), |l| format!("`{}`", l.trim()))
    };
    s.push_str(&format!(
        "; committed: {}, regenerated: {}",
        first(ra),
        first(rb)
    ));
    Some(s)
}

/// `count` lines after the first `start` as words (`line 7`, `lines 7–9`, `no line (after line 6)`).
fn span(start: usize, count: usize) -> String {
    match count {
        0 => format!("no line (after line {start})"),
        1 => format!("line {}", start + 1),
        n => format!("lines {}–{} ({n} lines)", start + 1, start + n),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_same_text_has_no_difference() {
        assert_eq!(difference("a\nb\n", "a\nb\n"), None);
        assert_eq!(difference("", ""), None);
    }

    #[test]
    fn one_changed_line_is_located_and_shown() {
        let s = difference("a\nb\nc\nd\n", "a\nb\nX\nd\n").unwrap();
        assert!(s.contains("has 4 lines, the regenerated one 4"), "{s}");
        assert!(
            s.contains("line 3 of the committed file against line 3 of the regenerated"),
            "{s}"
        );
        assert!(s.contains("committed: `c`, regenerated: `X`"), "{s}");
    }

    #[test]
    fn inserted_and_removed_lines_are_spans() {
        let s = difference("a\nb\n", "a\nx\ny\nb\n").unwrap();
        assert!(
            s.contains("no line (after line 1) of the committed file"),
            "{s}"
        );
        assert!(s.contains("lines 2–3 (2 lines) of the regenerated"), "{s}");
        assert!(s.contains("committed: (nothing), regenerated: `x`"), "{s}");
        let s = difference("a\nx\ny\nb\n", "a\nb\n").unwrap();
        assert!(
            s.contains("lines 2–3 (2 lines) of the committed file against no line (after line 1)"),
            "{s}"
        );
    }

    #[test]
    fn repeated_lines_do_not_make_the_spans_overlap() {
        // The common beginning and end may not share lines: "a a" against "a a a".
        let s = difference("a\na\n", "a\na\na\n").unwrap();
        assert!(
            s.contains("no line (after line 2) of the committed file against line 3"),
            "{s}"
        );
    }

    #[test]
    fn a_missing_final_newline_is_named() {
        let s = difference("a\nb\n", "a\nb").unwrap();
        assert!(s.contains("final newline"), "{s}");
    }

    #[test]
    fn libclang_file_names_are_those_clang_sys_loads() {
        for yes in [
            "libclang.so",
            "libclang.so.1",
            "libclang-14.so",
            "libclang-14.so.1",
            "libclang-14.0.6.so",
        ] {
            assert!(is_libclang(yes), "{yes}");
        }
        for no in [
            "libclang-cpp.so.14",
            "libclangAST.a",
            "libclang.a",
            "libclang-14.a",
            "libclang",
        ] {
            assert!(!is_libclang(no), "{no}");
        }
    }

    #[test]
    fn libclang_path_is_the_only_place_searched_when_set() {
        let dir = std::env::temp_dir().join(format!("xtask-libclang-{}", std::process::id()));
        let (with, without) = (dir.join("with"), dir.join("without"));
        fs::create_dir_all(&with).unwrap();
        fs::create_dir_all(&without).unwrap();
        fs::write(with.join("libclang-14.so.1"), b"").unwrap();
        let lib = with.join("libclang-14.so.1");
        // Set: the directory, or the file itself.
        assert_eq!(
            find_libclang_in(Some(with.as_os_str()), &[]),
            Ok(lib.clone())
        );
        assert_eq!(
            find_libclang_in(Some(lib.as_os_str()), &[]),
            Ok(lib.clone())
        );
        // Set to a place without one: not found, even though `dirs` has one.
        let e =
            find_libclang_in(Some(without.as_os_str()), std::slice::from_ref(&with)).unwrap_err();
        assert!(e.contains("LIBCLANG_PATH=") && e.contains("without"), "{e}");
        let e = find_libclang_in(
            Some(OsStr::new("/nonexistent")),
            std::slice::from_ref(&with),
        )
        .unwrap_err();
        assert!(e.contains("/nonexistent"), "{e}");
        // Unset: `dirs` are searched first.
        assert_eq!(
            find_libclang_in(None, &[without.clone(), with.clone()]),
            Ok(lib)
        );
        let _ = fs::remove_dir_all(&dir);
    }
}
