//! The committed MuJoCo bindings against what their generator writes, and whether it can run
//! here: what `cargo xtask bindings [--check]` and the suite's bindings step decide on before
//! they build anything.
//!
//! The generator is mujoco-sys's `mujoco-sys-bindings` binary (behind the crate's `bindgen`
//! feature, [`GENERATOR`]); it only writes the bindings to a file. bindgen loads libclang at run
//! time, so building the generator needs none and learns nothing: [`find_libclang`] looks for
//! one on the file system as clang-sys looks for it, so that a machine without one builds no
//! bindgen, and [`difference`] compares what was written with the committed file.
use std::ffi::OsStr;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The committed bindings, relative to the workspace root.
pub const COMMITTED: &str = "crates/mujoco-sys/src/bindings.rs";

/// The generator, for `cargo run` (`-- --out FILE`) and `cargo test`.
pub const GENERATOR: [&str; 6] = [
    "-p",
    "mujoco-sys",
    "--features",
    "bindgen",
    "--bin",
    "mujoco-sys-bindings",
];

/// What to do without libclang (after the reason).
pub const INSTALL_LIBCLANG: &str = "bindgen needs libclang: install libclang-dev (`apt-get \
    install libclang-dev`, or run `cargo xtask bindings` as root, which installs it), or set \
    LIBCLANG_PATH to the directory holding libclang.so";

/// `None` if `committed` and `fresh` are the same text, else a summary of where they differ:
/// each file's line count, the lines between their common beginning and common end on each
/// side, and the first of those lines.
pub fn difference(committed: &str, fresh: &str) -> Option<String> {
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

/// `Ok` if the committed text is the one the generator wrote to `fresh_path` (`fresh`), else
/// an error saying where they differ ([`difference`]) and what to do about it.
pub fn compare(committed: &str, fresh: &str, fresh_path: &Path) -> Result<(), String> {
    let Some(summary) = difference(committed, fresh) else {
        return Ok(());
    };
    Err(format!(
        "{COMMITTED} differs from the bindings bindgen generates from the installed MuJoCo \
         headers: {summary}.\n\
         The regenerated file is {fresh}; all of the difference: `diff -u {COMMITTED} {fresh}`.\n\
         If the headers or the generator's bindgen options changed on purpose, run `cargo xtask \
         bindings` and commit the result; if the committed file was edited by hand, restore it \
         (`git checkout {COMMITTED}`); otherwise another bindgen, libclang or rustfmt version \
         made it.",
        fresh = fresh_path.display()
    ))
}

/// Whether `name` is a libclang shared library's file name, as clang-sys looks for them
/// (`libclang.so`, `libclang-14.so`, `libclang.so.1`, `libclang-14.so.1`; not libclang-cpp).
pub fn is_libclang(name: &str) -> bool {
    let versioned = name.strip_prefix("libclang-").is_some_and(|rest| {
        !rest.starts_with("cpp") && (rest.ends_with(".so") || rest.contains(".so."))
    });
    name == "libclang.so" || name.starts_with("libclang.so.") || versioned
}

/// The first libclang (in name order) directly in `dir`.
fn in_dir(dir: &Path) -> Option<PathBuf> {
    let mut entries: Vec<PathBuf> = fs::read_dir(dir)
        .ok()?
        .flatten()
        .map(|e| e.path())
        .collect();
    entries.sort();
    entries.into_iter().find(|p| {
        p.is_file()
            && p.file_name()
                .and_then(OsStr::to_str)
                .is_some_and(is_libclang)
    })
}

/// The directories `sub` below those entries of `dir` whose name `keep` accepts, in name order.
fn below(dir: &Path, keep: impl Fn(&str) -> bool, sub: &str) -> Vec<PathBuf> {
    let mut names: Vec<String> = fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| e.file_name().into_string().ok())
        .filter(|n| keep(n))
        .collect();
    names.sort();
    names
        .iter()
        .map(|n| dir.join(n).join(sub))
        .filter(|d| d.is_dir())
        .collect()
}

/// The system directories libclang is looked for in, those of them that exist under `root`
/// (`/` on this machine), in order: `usr/lib/llvm-N/lib` (the highest N first), the multiarch
/// `usr/lib/*-linux-gnu`, `usr/lib64`, `usr/lib`, `usr/local/llvm*/lib`, `usr/local/lib64`,
/// `usr/local/lib`. Each is searched itself, not below it.
pub fn system_dirs(root: &Path) -> Vec<PathBuf> {
    let (lib, local) = (root.join("usr/lib"), root.join("usr/local"));
    let mut llvm = below(&lib, |n| n.starts_with("llvm-"), "lib");
    let version = |d: &PathBuf| {
        let name = d.parent().and_then(Path::file_name).and_then(OsStr::to_str);
        name.and_then(|n| n.strip_prefix("llvm-")?.parse::<u32>().ok())
    };
    llvm.sort_by_key(|d| std::cmp::Reverse(version(d)));
    let mut dirs = llvm;
    dirs.extend(below(&lib, |n| n.ends_with("-linux-gnu"), ""));
    dirs.extend([root.join("usr/lib64"), lib.clone()]);
    dirs.extend(below(&local, |n| n.starts_with("llvm"), "lib"));
    dirs.extend([local.join("lib64"), local.join("lib")]);
    dirs.retain(|d| d.is_dir());
    dirs
}

/// Where bindgen would load libclang from, looked for as clang-sys does at run time: only
/// `libclang_path` (the value of `LIBCLANG_PATH`, a file or a directory) when it is set, else
/// the first of `dirs` holding one. The error is a sentence fragment naming what was searched.
pub fn find_libclang_in(
    libclang_path: Option<&OsStr>,
    dirs: &[PathBuf],
) -> Result<PathBuf, String> {
    const NAMES: &str = "no libclang.so, libclang-N.so or libclang.so.N";
    if let Some(p) = libclang_path.map(Path::new) {
        let named = p
            .file_name()
            .and_then(OsStr::to_str)
            .is_some_and(is_libclang);
        if p.is_file() && named {
            return Ok(p.to_path_buf());
        }
        return in_dir(p).ok_or_else(|| {
            format!(
                "libclang is not installed where LIBCLANG_PATH={} points ({NAMES} there)",
                p.display()
            )
        });
    }
    dirs.iter().find_map(|d| in_dir(d)).ok_or_else(|| {
        let searched: Vec<String> = dirs.iter().map(|d| d.display().to_string()).collect();
        format!(
            "libclang is not installed ({NAMES} in {})",
            searched.join(", ")
        )
    })
}

/// Where bindgen would load libclang from on this machine, or why it could not (a sentence
/// fragment naming what was searched): `LIBCLANG_PATH` alone when set, else `llvm-config
/// --libdir` (when llvm-config is installed), the directories of `LD_LIBRARY_PATH`, then
/// [`system_dirs`]. Loads and builds nothing.
pub fn find_libclang() -> Result<PathBuf, String> {
    let mut dirs = Vec::new();
    if let Ok(out) = Command::new("llvm-config").arg("--libdir").output() {
        let text = String::from_utf8_lossy(&out.stdout);
        let libdir = text.lines().next().map(str::trim).filter(|l| !l.is_empty());
        dirs.extend(libdir.filter(|_| out.status.success()).map(PathBuf::from));
    }
    if let Some(v) = std::env::var_os("LD_LIBRARY_PATH") {
        dirs.extend(std::env::split_paths(&v));
    }
    dirs.extend(system_dirs(Path::new("/")));
    find_libclang_in(std::env::var_os("LIBCLANG_PATH").as_deref(), &dirs)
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
    fn a_difference_fails_the_comparison_with_the_summary_and_what_to_do() {
        let fresh = Path::new("/t/target/mujoco-sys-bindings.rs");
        assert_eq!(compare("a\n", "a\n", fresh), Ok(()));
        let e = compare("a\nc\n", "a\nX\n", fresh).unwrap_err();
        assert!(e.starts_with(COMMITTED), "{e}");
        assert!(e.contains("committed: `c`, regenerated: `X`"), "{e}");
        assert!(
            e.contains(&format!("`diff -u {COMMITTED} {}`", fresh.display())),
            "{e}"
        );
        assert!(e.contains("run `cargo xtask bindings`"), "{e}");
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

    fn dirs(root: &Path, rel: &[&str]) -> Vec<PathBuf> {
        let dirs: Vec<PathBuf> = rel.iter().map(|r| root.join(r)).collect();
        for d in &dirs {
            fs::create_dir_all(d).unwrap();
        }
        dirs
    }

    #[test]
    fn libclang_path_is_the_only_place_searched_when_set() {
        let tmp = tempfile::tempdir().unwrap();
        let [with, without] =
            <[PathBuf; 2]>::try_from(dirs(tmp.path(), &["with", "without"])).unwrap();
        let lib = with.join("libclang-14.so.1");
        fs::write(&lib, b"").unwrap();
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
        let both = [without.clone(), with.clone()];
        let e = find_libclang_in(Some(without.as_os_str()), &both).unwrap_err();
        assert!(e.contains("LIBCLANG_PATH=") && e.contains("without"), "{e}");
        let e = find_libclang_in(Some(OsStr::new("/nonexistent")), &both).unwrap_err();
        assert!(e.contains("LIBCLANG_PATH=/nonexistent"), "{e}");
        // Unset: the first of `dirs` holding one.
        assert_eq!(find_libclang_in(None, &both), Ok(lib));
    }

    #[test]
    fn unset_the_directories_are_searched_in_order_each_itself_and_all_named_when_none_has_one() {
        let tmp = tempfile::tempdir().unwrap();
        let d = dirs(tmp.path(), &["a", "b", "c/deeper"]);
        // Below a directory does not count; libclang-cpp and static archives are no libclang.
        fs::write(d[2].join("libclang.so"), b"").unwrap();
        fs::write(d[0].join("libclang-cpp.so.14"), b"").unwrap();
        fs::write(d[0].join("libclang.a"), b"").unwrap();
        let searched = [d[0].clone(), d[1].clone(), tmp.path().join("c")];
        let e = find_libclang_in(None, &searched).unwrap_err();
        for dir in &searched {
            assert!(e.contains(&dir.display().to_string()), "{e}");
        }
        assert!(!e.contains("LIBCLANG_PATH"), "{e}");
        // The earlier directory wins, and a broken link is no library.
        std::os::unix::fs::symlink(tmp.path().join("gone"), d[0].join("libclang.so")).unwrap();
        fs::write(d[1].join("libclang-14.so.1"), b"").unwrap();
        fs::write(d[1].join("libclang.so.1"), b"").unwrap();
        assert_eq!(
            find_libclang_in(None, &[d[2].clone(), d[1].clone()]),
            Ok(d[2].join("libclang.so"))
        );
        assert_eq!(
            find_libclang_in(None, &searched),
            Ok(d[1].join("libclang-14.so.1"))
        );
    }

    #[test]
    fn the_system_directories_are_the_llvm_ones_newest_first_then_the_library_ones() {
        let tmp = tempfile::tempdir().unwrap();
        let root = tmp.path();
        dirs(
            root,
            &[
                "usr/lib/llvm-9/lib",
                "usr/lib/llvm-14/lib",
                "usr/lib/llvm-15",
                "usr/lib/x86_64-linux-gnu",
                "usr/lib/python3",
                "usr/local/llvm17/lib",
                "usr/local/lib",
            ],
        );
        let expected: Vec<PathBuf> = [
            "usr/lib/llvm-14/lib",
            "usr/lib/llvm-9/lib",
            "usr/lib/x86_64-linux-gnu",
            "usr/lib",
            "usr/local/llvm17/lib",
            "usr/local/lib",
        ]
        .iter()
        .map(|d| root.join(d))
        .collect();
        assert_eq!(system_dirs(root), expected);
        // A libclang in the fake tree is found there, the newest LLVM's first.
        fs::write(root.join("usr/lib/llvm-9/lib/libclang-9.so"), b"").unwrap();
        fs::write(root.join("usr/local/lib/libclang.so"), b"").unwrap();
        assert_eq!(
            find_libclang_in(None, &system_dirs(root)),
            Ok(root.join("usr/lib/llvm-9/lib/libclang-9.so"))
        );
        fs::write(root.join("usr/lib/llvm-14/lib/libclang-14.so"), b"").unwrap();
        assert_eq!(
            find_libclang_in(None, &system_dirs(root)),
            Ok(root.join("usr/lib/llvm-14/lib/libclang-14.so"))
        );
    }
}
