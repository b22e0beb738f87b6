//! The crate's modules form layers without a circle (issue 25): each module uses only modules
//! of its own layer or of the layers below, and no module uses itself through others.
//!
//! The test reads `src/**/*.rs`, takes every `crate::…` and `super::…` path in the code and
//! every path through a module declared in the file's own (`analysis::sections::…` in `lib.rs`),
//! use trees expanded and comments left out, resolves it to the module it names (the longest
//! known module prefix; an item of the crate root is the root's, `crate`) and checks each edge
//! against [`LAYERS`]. A new module must be placed in the table, and its file must say its job and its
//! layer in its first line, a paragraph of its own (`//! Layer N (name): …`).

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

/// The layers, lowest first: a module may use its own layer's modules (without a circle) and
/// those of the layers below, never one above.
const LAYERS: &[(&str, &[&str])] = &[
    // Run directories read, options, statistics: nothing of the report.
    ("base", &["error", "run", "stats", "options", "summary"]),
    // Runs with their numbers for the chosen score, loaded, pooled into groups; the runs,
    // controllers and bodies the gallery shows.
    (
        "runs",
        &[
            "runs",
            "runs::metrics",
            "runs::bodies",
            "runs::load",
            "runs::groups",
            "runs::gallery",
        ],
    ),
    // Tidy tables and the body-set tables as data.
    ("tables", &["tables", "tables::tidy", "tables::bodies"]),
    // Tests, comparisons and verdicts, as data: no Markdown, no file.
    (
        "analysis",
        &[
            "analysis",
            "analysis::samples",
            "analysis::verdict",
            "analysis::bodysets",
            "analysis::sections",
        ],
    ),
    // Drawing, the figures drawn from the groups and the analysis, the gallery's animations
    // (drawn by a frame source).
    (
        "figures",
        &[
            "figures",
            "figures::plot",
            "figures::draw",
            "figures::gallery",
        ],
    ),
    // The files written, `report.md` and its gallery section.
    (
        "document",
        &[
            "document",
            "document::files",
            "document::render",
            "document::gallery",
        ],
    ),
    // `build`, `compare` and the gallery's entry (`add_to_report`).
    ("entry", &["crate", "compare", "gallery"]),
];

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// Every `.rs` file under `dir`, sorted.
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// The module a file holds: `lib.rs` is `crate`, `a/mod.rs` and `a.rs` are `a`, `a/b.rs` is
/// `a::b`.
fn module_of(rel: &Path) -> String {
    let mut parts: Vec<String> = rel
        .iter()
        .map(|s| s.to_string_lossy().into_owned())
        .collect();
    let file = parts.pop().unwrap();
    let stem = file.trim_end_matches(".rs");
    if stem != "mod" && !(parts.is_empty() && stem == "lib") {
        parts.push(stem.to_string());
    }
    if parts.is_empty() {
        "crate".to_string()
    } else {
        parts.join("::")
    }
}

fn is_ident(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// The paths of a use tree starting at `s` (just after a `::`): `a::b`, `{a, b::{c, self}}`, `*`.
/// Returns the paths (segments) and how many bytes were read.
fn use_tree(s: &str) -> (Vec<Vec<String>>, usize) {
    let s_trim = s.trim_start();
    let skipped = s.len() - s_trim.len();
    if let Some(rest) = s_trim.strip_prefix('{') {
        let mut paths = Vec::new();
        let mut at = 0;
        loop {
            let tail = &rest[at..];
            let t = tail.trim_start();
            at += tail.len() - t.len();
            if t.starts_with('}') {
                at += 1;
                break;
            }
            if t.starts_with(',') {
                at += 1;
                continue;
            }
            let (sub, n) = use_tree(t);
            assert!(
                n > 0,
                "cannot read the use tree at `{}`",
                &t[..t.len().min(40)]
            );
            paths.extend(sub);
            at += n;
        }
        return (paths, skipped + 1 + at);
    }
    // A path: ident (:: ident)* [:: tree]
    let mut seg = Vec::new();
    let mut at = 0;
    loop {
        let t = &s_trim[at..];
        if t.starts_with('*') {
            at += 1;
            break;
        }
        let n = t.find(|c: char| !is_ident(c)).unwrap_or(t.len());
        if n == 0 {
            break;
        }
        seg.push(t[..n].to_string());
        at += n;
        if s_trim[at..].starts_with("::") {
            at += 2;
            if s_trim[at..].trim_start().starts_with('{') {
                let (sub, m) = use_tree(&s_trim[at..]);
                at += m;
                let paths = sub
                    .into_iter()
                    .map(|p| seg.iter().cloned().chain(p).collect())
                    .collect();
                return (paths, skipped + at);
            }
        } else {
            break;
        }
    }
    (vec![seg], skipped + at)
}

/// Whether `rest` begins a path through a module declared in the module `here` (`ident::`, not
/// itself after a `::`).
fn through_child(rest: &str, before: &str, here: &[String], modules: &BTreeSet<String>) -> bool {
    let n = rest.find(|c: char| !is_ident(c)).unwrap_or(0);
    if before.ends_with("::") || n == 0 || !rest[n..].starts_with("::") {
        return false;
    }
    let child: Vec<&str> = here
        .iter()
        .map(String::as_str)
        .chain([&rest[..n]])
        .collect();
    modules.contains(&child.join("::"))
}

/// One use of a module by another, where it is written.
#[derive(Clone, Debug)]
struct Edge {
    from: String,
    to: String,
    file: String,
    line: usize,
    path: String,
}

/// The module `path` (after `crate::` or resolved from `super::`) names: its longest prefix
/// that is a module, else the crate root.
fn resolve(path: &[String], modules: &BTreeSet<String>) -> String {
    let path: Vec<&str> = path
        .iter()
        .map(String::as_str)
        .filter(|s| *s != "self")
        .collect();
    (1..=path.len())
        .rev()
        .map(|n| path[..n].join("::"))
        .find(|m| modules.contains(m))
        .unwrap_or_else(|| "crate".to_string())
}

/// Every module-to-module use in the crate's sources.
fn edges() -> (BTreeSet<String>, Vec<Edge>, BTreeMap<String, Vec<String>>) {
    let root = src();
    let mut files = Vec::new();
    rust_files(&root, &mut files);
    let modules: BTreeSet<String> = files
        .iter()
        .map(|f| module_of(f.strip_prefix(&root).unwrap()))
        .collect();
    let mut out = Vec::new();
    let mut first_lines = BTreeMap::new();
    for f in &files {
        let rel = f.strip_prefix(&root).unwrap();
        let shown = format!("src/{}", rel.display());
        let module = module_of(rel);
        let text = fs::read_to_string(f).unwrap();
        first_lines.insert(
            module.clone(),
            text.lines().take(2).map(String::from).collect(),
        );
        // `super` of the file's module; inside an inline module (`mod tests { … }`, at the end
        // of a file) `super` is the file's module itself.
        let parts: Vec<String> = if module == "crate" {
            Vec::new()
        } else {
            module.split("::").map(String::from).collect()
        };
        // The code without its comments (each comment line blanked, so that offsets keep their
        // line), and where an inline module begins.
        let mut code = String::new();
        let mut inline_at = None;
        for line in text.lines() {
            let t = line.trim_start();
            let words: Vec<&str> = t.split_whitespace().collect();
            if !t.starts_with("//") && inline_at.is_none() {
                if let Some(p) = words.iter().position(|w| *w == "mod") {
                    if words.get(p + 2) == Some(&"{") {
                        inline_at = Some((code.len(), words[p + 1].to_string()));
                    }
                }
            }
            if !t.starts_with("//") {
                code.push_str(line);
            }
            code.push('\n');
        }
        let mut at = 0;
        while at < code.len() {
            let rest = &code[at..];
            let starts = at == 0 || !code[..at].ends_with(is_ident);
            let mut here = parts.clone();
            if let Some((from, name)) = &inline_at {
                if at >= *from {
                    here.push(name.clone());
                }
            }
            let (base, skip): (Vec<String>, usize) = if starts && rest.starts_with("crate::") {
                (Vec::new(), "crate::".len())
            } else if starts && rest.starts_with("super::") {
                let mut skip = 0;
                while code[at + skip..].starts_with("super::") {
                    here.pop();
                    skip += "super::".len();
                }
                (here, skip)
            } else if starts && through_child(rest, &code[..at], &here, &modules) {
                // A path through a module declared in this one (`analysis::sections::…` in
                // `lib.rs`, `pub use error::Error`).
                (here, 0)
            } else {
                at += rest.chars().next().map_or(1, char::len_utf8);
                continue;
            };
            let (paths, n) = use_tree(&code[at + skip..]);
            let line = code[..at].matches('\n').count() + 1;
            for p in paths {
                let full: Vec<String> = base.iter().cloned().chain(p).collect();
                let to = resolve(&full, &modules);
                if to != module {
                    out.push(Edge {
                        from: module.clone(),
                        to,
                        file: shown.clone(),
                        line,
                        path: full.join("::"),
                    });
                }
            }
            at += skip + n.max(1);
        }
    }
    (modules, out, first_lines)
}

fn layer_of(module: &str) -> Option<(usize, &'static str)> {
    LAYERS
        .iter()
        .enumerate()
        .find(|(_, (_, ms))| ms.contains(&module))
        .map(|(k, (name, _))| (k, *name))
}

#[test]
fn every_module_is_in_a_layer_and_says_so() {
    let (modules, _, first_lines) = edges();
    let mut wrong = Vec::new();
    for m in &modules {
        match layer_of(m) {
            None => wrong.push(format!("module `{m}` is in no layer of tests/layers.rs")),
            Some((k, name)) => {
                let lines = &first_lines[m];
                let first = lines.first().map_or("", String::as_str);
                let says = format!("//! Layer {k} ({name}): ");
                if !first.starts_with(&says) {
                    wrong.push(format!(
                        "module `{m}`: its first line should be `{says}…`, is `{first}`"
                    ));
                }
                // One line: a blank doc line or code follows it.
                if lines
                    .get(1)
                    .is_some_and(|l| l.starts_with("//!") && l != "//!")
                {
                    wrong.push(format!(
                        "module `{m}`: its first doc paragraph is not one line"
                    ));
                }
            }
        }
    }
    for (_, ms) in LAYERS {
        for m in *ms {
            if !modules.contains(*m) {
                wrong.push(format!("tests/layers.rs lists `{m}`, which has no file"));
            }
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

#[test]
fn no_module_uses_a_layer_above_it() {
    let (_, edges, _) = edges();
    let mut wrong = Vec::new();
    for e in &edges {
        let (Some((a, an)), Some((b, bn))) = (layer_of(&e.from), layer_of(&e.to)) else {
            continue; // reported by every_module_is_in_a_layer_and_says_so
        };
        if b > a {
            wrong.push(format!(
                "{}:{}: `{}` (layer {a}, {an}) uses `{}` (layer {b}, {bn}): `{}`",
                e.file, e.line, e.from, e.to, e.path
            ));
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

#[test]
fn no_module_uses_itself_through_others() {
    let (modules, edges, _) = edges();
    let mut next: BTreeMap<&str, BTreeMap<&str, &Edge>> = BTreeMap::new();
    for e in &edges {
        next.entry(&e.from).or_default().entry(&e.to).or_insert(e);
    }
    // Depth-first search; a module met again on the current path closes a circle.
    fn visit<'a>(
        m: &'a str,
        next: &BTreeMap<&'a str, BTreeMap<&'a str, &'a Edge>>,
        path: &mut Vec<&'a str>,
        done: &mut BTreeSet<&'a str>,
    ) -> Option<Vec<&'a str>> {
        if let Some(k) = path.iter().position(|p| *p == m) {
            let mut circle = path[k..].to_vec();
            circle.push(m);
            return Some(circle);
        }
        if !done.insert(m) {
            return None;
        }
        path.push(m);
        for to in next.get(m).into_iter().flat_map(|t| t.keys()) {
            if let Some(c) = visit(to, next, path, done) {
                return Some(c);
            }
        }
        path.pop();
        None
    }
    let mut done = BTreeSet::new();
    for m in &modules {
        let mut path = Vec::new();
        if let Some(circle) = visit(m, &next, &mut path, &mut done) {
            let steps: Vec<String> = circle
                .windows(2)
                .map(|w| {
                    let e = next[w[0]][w[1]];
                    format!(
                        "  `{}` uses `{}` ({}:{}: `{}`)",
                        e.from, e.to, e.file, e.line, e.path
                    )
                })
                .collect();
            panic!("a circle: {}\n{}", circle.join(" → "), steps.join("\n"));
        }
    }
}

/// The reader itself: use trees, `super`, the root's items.
#[test]
fn the_reader_reads_use_trees() {
    let (p, _) = use_tree("{a::{self, b}, c, d::*};");
    assert_eq!(
        p,
        vec![
            vec!["a".to_string(), "self".into()],
            vec!["a".into(), "b".into()],
            vec!["c".into()],
            vec!["d".into()],
        ]
    );
    let modules: BTreeSet<String> = ["a", "a::b"].iter().map(|s| s.to_string()).collect();
    let r = |s: &[&str]| {
        resolve(
            &s.iter().map(|x| x.to_string()).collect::<Vec<_>>(),
            &modules,
        )
    };
    assert_eq!(r(&["a", "b", "f"]), "a::b");
    assert_eq!(r(&["a", "self"]), "a");
    assert_eq!(r(&["Score"]), "crate");
    assert_eq!(module_of(Path::new("a/mod.rs")), "a");
    assert_eq!(module_of(Path::new("a/b.rs")), "a::b");
    assert_eq!(module_of(Path::new("lib.rs")), "crate");
}
