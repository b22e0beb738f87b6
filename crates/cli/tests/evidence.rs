//! The evidence the documentation cites exists and says what the documentation says: every
//! link in the docs resolves, and every verdict table in `docs/fidelity.md` is the
//! "Verdicts" sections of a fresh `generalist report` of the committed study it names.
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap()
}

/// Every Markdown file of the documentation: `docs/**`, the READMEs, BENCHMARKS.md.
fn documents() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let Ok(entries) = fs::read_dir(dir) else {
            return;
        };
        for e in entries.flatten() {
            let p = e.path();
            let name = e.file_name();
            let name = name.to_string_lossy();
            if p.is_dir() {
                // Run directories hold no documentation.
                if !name.starts_with("run-") && name != "target" && !name.starts_with('.') {
                    walk(&p, out);
                }
            } else if name.ends_with(".md") {
                out.push(p);
            }
        }
    }
    let r = root();
    let mut out = Vec::new();
    walk(&r.join("docs"), &mut out);
    for f in ["README.md", "BENCHMARKS.md"] {
        out.push(r.join(f));
    }
    for e in fs::read_dir(r.join("crates")).unwrap().flatten() {
        let readme = e.path().join("README.md");
        if readme.exists() {
            out.push(readme);
        }
    }
    out.sort();
    out
}

/// The targets of the Markdown links `[text](target)` and images `![alt](target)` in `text`
/// that point into the repository (no scheme, no pure anchor), without their anchor.
fn local_links(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(k) = rest.find("](") {
        rest = &rest[k + 2..];
        let end = rest.find(')').unwrap_or(rest.len());
        let target = rest[..end].trim();
        let target = target.split_whitespace().next().unwrap_or("");
        let path = target.split('#').next().unwrap_or("");
        if !path.is_empty() && !path.contains("://") && !path.starts_with("mailto:") {
            out.push(path.to_string());
        }
    }
    out
}

#[test]
fn the_link_finder_finds_what_it_must() {
    let text = "see [a](docs/a.md#x), ![f](f.png), [web](https://x.org/y), [here](#top), \
                [b](../b.csv \"title\")";
    assert_eq!(local_links(text), ["docs/a.md", "f.png", "../b.csv"]);
}

#[test]
fn every_link_in_the_docs_resolves() {
    let mut broken = Vec::new();
    let docs = documents();
    assert!(docs.len() > 10, "found only {docs:?}");
    for doc in &docs {
        let text = fs::read_to_string(doc).unwrap();
        for target in local_links(&text) {
            let path = doc.parent().unwrap().join(&target);
            if !path.exists() {
                broken.push(format!(
                    "{} -> {target}",
                    doc.strip_prefix(root()).unwrap_or(doc).display()
                ));
            }
        }
    }
    assert!(
        broken.is_empty(),
        "{} broken links:\n{}",
        broken.len(),
        broken.join("\n")
    );
}

/// The "Verdicts" sections of a report: each from its `#### Verdicts` heading to the line
/// that says how the runs ended.
fn verdict_sections(md: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut current: Option<Vec<&str>> = None;
    for line in md.lines() {
        if line.starts_with("#### Verdicts") {
            current = Some(Vec::new());
        }
        if let Some(lines) = current.as_mut() {
            lines.push(line);
            if line.starts_with("Runs ended by") {
                out.push(lines.join("\n"));
                current = None;
            }
        }
    }
    out
}

/// The blocks of `docs/fidelity.md` between `<!-- verdicts: DIR -->` and
/// `<!-- /verdicts -->`: (DIR, their verdict sections).
fn doc_blocks(doc: &str) -> Vec<(String, Vec<String>)> {
    let mut out = Vec::new();
    let mut rest = doc;
    while let Some(k) = rest.find("<!-- verdicts: ") {
        rest = &rest[k + "<!-- verdicts: ".len()..];
        let close = rest.find("-->").expect("an unclosed verdicts marker");
        let dir = rest[..close].trim().to_string();
        let end = rest
            .find("<!-- /verdicts -->")
            .unwrap_or_else(|| panic!("the verdicts block of {dir} has no end marker"));
        out.push((dir, verdict_sections(&rest[close + 3..end])));
        rest = &rest[end..];
    }
    out
}

/// `doc` with the block of `dir` holding `sections` instead of what it held.
fn with_block(doc: &str, dir: &str, sections: &[String]) -> String {
    let open = format!("<!-- verdicts: {dir} -->");
    let start = doc.find(&open).unwrap() + open.len();
    let end = start + doc[start..].find("<!-- /verdicts -->").unwrap();
    format!(
        "{}\n\n{}\n\n{}",
        &doc[..start],
        sections.join("\n\n"),
        &doc[end..]
    )
}

#[test]
fn every_verdict_in_the_fidelity_doc_is_a_fresh_report_of_its_committed_study() {
    let path = root().join("docs/fidelity.md");
    let mut doc = fs::read_to_string(&path).unwrap();
    let update = std::env::var_os("UPDATE_DOCS").is_some();
    let blocks = doc_blocks(&doc);
    assert!(
        blocks.len() >= 3,
        "docs/fidelity.md has {} verdict blocks; the CartPole Fig. 5 readings and the medium \
         studies have one each",
        blocks.len()
    );
    let tmp = tempfile::tempdir().unwrap();
    for (k, (dir, committed)) in blocks.iter().enumerate() {
        let study = root().join(dir);
        assert!(study.is_dir(), "{dir}: no such committed study");
        let out = tmp.path().join(format!("report-{k}"));
        let status = Command::new(env!("CARGO_BIN_EXE_generalist"))
            .args(["report", "--no-gallery", "--out"])
            .arg(&out)
            .arg(&study)
            .output()
            .unwrap();
        assert!(
            status.status.success(),
            "generalist report {dir}: {}",
            String::from_utf8_lossy(&status.stderr)
        );
        let fresh = verdict_sections(&fs::read_to_string(out.join("report.md")).unwrap());
        assert!(!fresh.is_empty(), "{dir}: the fresh report has no verdicts");
        if update {
            doc = with_block(&doc, dir, &fresh);
            continue;
        }
        assert!(
            committed == &fresh,
            "the verdicts of {dir} in docs/fidelity.md are not what `generalist report {dir}` \
             prints now: `UPDATE_DOCS=1 cargo test -p generalist-cli --test evidence` copies \
             them, then read the diff.\ndoc:\n{}\n\nfresh:\n{}",
            committed.join("\n\n"),
            fresh.join("\n\n")
        );
    }
    if update {
        fs::write(&path, doc).unwrap();
        panic!(
            "docs/fidelity.md's verdict blocks rewritten; run the test again without UPDATE_DOCS"
        );
    }
}

#[test]
fn a_doc_block_that_differs_from_the_report_is_caught() {
    let section = "#### Verdicts: x\n\n| c | holds |\n\nRuns ended by (budget): a 1.";
    let doc = format!("<!-- verdicts: docs/x -->\n{section}\n<!-- /verdicts -->");
    let blocks = doc_blocks(&doc);
    assert_eq!(blocks, [("docs/x".to_string(), vec![section.to_string()])]);
    let edited = doc.replace("holds", "does not hold");
    assert_ne!(doc_blocks(&edited), blocks);
    // Rewriting a block puts the fresh sections in and keeps what is around it.
    let around = format!("before\n{doc}\nafter");
    let fresh = vec![section.replace("holds", "points the paper's way")];
    let rewritten = with_block(&around, "docs/x", &fresh);
    assert!(rewritten.starts_with("before\n") && rewritten.ends_with("\nafter"));
    assert_eq!(doc_blocks(&rewritten), [("docs/x".to_string(), fresh)]);
}
