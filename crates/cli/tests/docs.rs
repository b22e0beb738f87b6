//! The documentation and the binary agree: `docs/cli.md` is the binary's own help, every
//! `--flag` the documentation names exists (or belongs to a named other tool), and every flag
//! of the binary is in `docs/cli.md`.
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The command-line reference in Markdown: one section per command, its long help verbatim.
fn markdown() -> String {
    let mut root = generalist_cli::command();
    root.build();
    let mut out = String::from(
        "# Command-line reference\n\n\
         Every command's `--help`, as `generalist` prints it. Generated from the binary's own \
         definitions: `UPDATE_DOCS=1 cargo test -p generalist-cli --test docs` rewrites this \
         file; the same test without `UPDATE_DOCS` fails when it is out of date.\n",
    );
    let mut todo = vec![root];
    while let Some(mut cmd) = todo.pop() {
        let name = cmd.get_bin_name().unwrap_or(cmd.get_name()).to_string();
        let help = cmd.render_long_help().to_string();
        out.push_str(&format!(
            "\n## `{name}`\n\n```text\n{}\n```\n",
            help.trim_end()
        ));
        let mut subs: Vec<clap::Command> = cmd.get_subcommands().cloned().collect();
        subs.reverse();
        todo.extend(subs);
    }
    out
}

/// Every long flag any command takes (`--help` and `--version` included).
fn long_flags() -> Vec<String> {
    let mut root = generalist_cli::command();
    root.build();
    let mut flags = vec!["--help".to_string(), "--version".to_string()];
    let mut todo = vec![root];
    while let Some(cmd) = todo.pop() {
        for a in cmd.get_arguments() {
            if let Some(l) = a.get_long() {
                flags.push(format!("--{l}"));
            }
            for alias in a.get_all_aliases().unwrap_or_default() {
                flags.push(format!("--{alias}"));
            }
        }
        todo.extend(cmd.get_subcommands().cloned());
    }
    flags.sort();
    flags.dedup();
    flags
}

#[test]
fn the_command_line_reference_is_the_binary_s_help() {
    let path = root().join("docs/cli.md");
    let now = markdown();
    if std::env::var_os("UPDATE_DOCS").is_some() {
        std::fs::write(&path, &now).unwrap();
        panic!("docs/cli.md rewritten; run the test again without UPDATE_DOCS");
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == now,
        "docs/cli.md is out of date with the binary's help: run `UPDATE_DOCS=1 cargo test -p \
         generalist-cli --test docs`, then check the diff"
    );
}

/// Flags of other tools the documentation shows, by tool.
const OTHER_TOOLS: &[(&str, &[&str])] = &[
    (
        "cargo",
        &[
            "--release",
            "--bench",
            "--example",
            "--workspace",
            "--test",
            "--path",
            "--locked",
            "--features",
            "--no-default-features",
            "--all-targets",
            "--check",
            "--ignored",
            "--test-threads",
            "--nocapture",
            "--all",
            "--package",
            "--no-run",
            "--lib",
            "--timings",
        ],
    ),
    (
        "criterion",
        &[
            "--measurement-time",
            "--warm-up-time",
            "--save-baseline",
            "--baseline",
        ],
    ),
    (
        "sbatch / scontrol",
        &[
            "--array",
            "--dependency",
            "--export",
            "--parsable",
            "--requeue",
            "--signal",
            "--open-mode",
            "--output",
            "--error",
            "--job-name",
            "--cpus-per-task",
            "--mem",
            "--time",
            "--partition",
            "--account",
            "--qos",
            "--gres",
            "--constraint",
            "--mail-type",
            "--mem-per-cpu",
            "--no-requeue",
            "--batch",
        ],
    ),
    (
        "cargo xtask",
        &[
            "--no-cluster",
            "--study",
            "--python",
            "--python-package",
            "--envpool",
            "--quick",
            "--no-python",
            "--slow",
        ],
    ),
    ("pip", &["--no-deps", "--no-binary", "--dest", "--upgrade"]),
    ("perf report", &["--no-children", "--sort"]),
    ("mypy / basedpyright", &["--strict", "--pythonpath"]),
];

/// Every `--flag` in `text`, outside URLs.
fn flags_in(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let b = text.as_bytes();
    let mut k = 0;
    while let Some(at) = text[k..].find("--") {
        let start = k + at;
        k = start + 2;
        let before = if start == 0 { b' ' } else { b[start - 1] };
        if before.is_ascii_alphanumeric() || before == b'-' || before == b'/' {
            continue;
        }
        let end = text[k..]
            .find(|c: char| !(c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-'))
            .map_or(text.len(), |e| k + e);
        let flag = text[start..end].trim_end_matches('-');
        if flag.len() > 3 && flag.as_bytes()[2].is_ascii_lowercase() {
            out.push(flag.to_string());
        }
    }
    out
}

#[test]
fn every_flag_the_documentation_names_exists() {
    let mut ours = long_flags();
    // The Python benches' own flags, read from their argparse calls.
    for script in ["bench_python.py", "bench_envpool.py"] {
        let bench =
            std::fs::read_to_string(root().join("crates/python/benches").join(script)).unwrap();
        ours.extend(
            bench
                .split("add_argument(\"")
                .skip(1)
                .filter_map(|rest| rest.split('"').next())
                .filter(|f| f.starts_with("--"))
                .map(str::to_string),
        );
    }
    let mut docs: Vec<PathBuf> = vec![root().join("README.md"), root().join("BENCHMARKS.md")];
    for e in std::fs::read_dir(root().join("docs")).unwrap().flatten() {
        if e.path().extension().is_some_and(|x| x == "md") {
            docs.push(e.path());
        }
    }
    let mut unknown = Vec::new();
    for doc in &docs {
        let text = std::fs::read_to_string(doc).unwrap();
        for f in flags_in(&text) {
            let other = OTHER_TOOLS.iter().any(|(_, fs)| fs.contains(&f.as_str()));
            if !ours.contains(&f) && !other {
                unknown.push(format!(
                    "{}: {f}",
                    doc.file_name().unwrap().to_string_lossy()
                ));
            }
        }
    }
    unknown.sort();
    unknown.dedup();
    assert!(
        unknown.is_empty(),
        "the documentation names flags that `generalist` does not have (and no other tool in \
         OTHER_TOOLS does):\n{}",
        unknown.join("\n")
    );
}

/// Checked against the committed `docs/cli.md`, not against `reference::markdown()`: the page
/// the binary would generate is made from the same definitions as `long_flags()`, so a flag
/// missing from the committed page would not be caught by comparing the two.
#[test]
fn every_flag_of_the_binary_is_in_the_reference() {
    let reference = std::fs::read_to_string(root().join("docs/cli.md")).unwrap();
    let documented = flags_in(&reference);
    let flags = long_flags();
    assert!(flags.len() > 20, "only {flags:?}");
    for f in flags {
        assert!(documented.contains(&f), "{f} is not in docs/cli.md");
    }
    assert!(flags_in("see --out-dir, not-a--flag, https://x/--y").contains(&"--out-dir".into()));
    assert_eq!(flags_in("a-b--c --d e").len(), 0);
}
