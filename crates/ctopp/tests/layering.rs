//! The import graph of each crate is a DAG, and the library's modules only import from their own
//! layer or the ones below it (README, *Architecture*). Reads every `crate::` path outside
//! comments, so a new upward import or cycle fails here before review.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

/// The library's layers, bottom first; a module's layer is its first path segment.
const LIBRARY_LAYERS: &[&[&str]] = &[
    &["cancel", "error", "input", "series"],
    &["model"],
    &["discrete"],
    &["solver"],
    &["outcome"],
    &["strategy"],
    &["pipeline"],
];

/// How deep a module path goes before it names one node of the graph: the library's layer
/// folders hold modules (`solver::ipm`), the front ends are one node per file.
struct Crate {
    src: PathBuf,
    node_depth: usize,
}

fn manifest() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in fs::read_dir(dir).expect("source folder readable") {
        let path = entry.expect("folder entry").path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// `a/b/mod.rs` → `["a", "b"]`, `a/c.rs` → `["a", "c"]`, `lib.rs`/`main.rs` → `[]`.
fn module_path(src: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src).expect("file under src");
    let mut parts: Vec<String> = rel
        .iter()
        .map(|p| p.to_string_lossy().trim_end_matches(".rs").to_string())
        .collect();
    if matches!(
        parts.last().map(String::as_str),
        Some("mod" | "lib" | "main")
    ) {
        parts.pop();
    }
    parts
}

/// The code of a line without its `//` comment (doc comments included).
fn code(line: &str) -> &str {
    match line.find("//") {
        Some(i) => &line[..i],
        None => line,
    }
}

/// Every `crate::a::b…` and `super::…` path in `text` outside comments, as the segments of
/// the module path it names (`super::` resolved against `module`, the file's own path; the
/// test modules' `use super::*` names the file itself and is skipped).
fn crate_paths(text: &str, module: &[String]) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    for line in text.lines().map(code) {
        assert!(
            !line.contains("crate::{"),
            "write each import as its own `use crate::module::…` line: {line}"
        );
        for (prefix, base) in [("crate::", &[][..]), ("super::", parent(module))] {
            let mut rest = line;
            while let Some(i) = rest.find(prefix) {
                let before = rest[..i].chars().last();
                rest = &rest[i + prefix.len()..];
                if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':') {
                    continue; // part of a longer path: `mycrate::`, `super::super::`
                }
                let path: String = rest
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':' || *c == '*')
                    .collect();
                if path == "*" {
                    continue;
                }
                let mut segments = base.to_vec();
                segments.extend(
                    path.split("::")
                        .filter(|s| !s.is_empty() && *s != "*")
                        .map(str::to_string),
                );
                out.push(segments);
            }
        }
    }
    out
}

fn parent(module: &[String]) -> &[String] {
    &module[..module.len().saturating_sub(1)]
}

/// The graph's nodes (module paths cut at `node_depth`) and its edges, including a parent's
/// `mod child` declarations (a parent re-exports its children, so a child importing through
/// its parent is a cycle).
fn graph(krate: &Crate) -> BTreeMap<String, BTreeSet<String>> {
    let mut files = Vec::new();
    rust_files(&krate.src, &mut files);
    let mut nodes = BTreeSet::new();
    let mut modules = Vec::new();
    for file in &files {
        let path = module_path(&krate.src, file);
        nodes.insert(node_of(&path, krate.node_depth));
        modules.push((file, path));
    }
    let mut edges: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (file, path) in modules {
        let from = node_of(&path, krate.node_depth);
        let text = fs::read_to_string(file).expect("source readable");
        let targets = edges.entry(from.clone()).or_default();
        for target in crate_paths(&text, &path) {
            let to = resolve(&target, &nodes);
            if to != from {
                targets.insert(to);
            }
        }
        if path.len() < krate.node_depth {
            for child in nodes.iter().filter(|n| is_child(&from, n)) {
                targets.insert(child.clone());
            }
        }
    }
    edges
}

fn node_of(path: &[String], depth: usize) -> String {
    path.iter()
        .take(depth)
        .cloned()
        .collect::<Vec<_>>()
        .join("::")
}

fn is_child(parent: &str, node: &str) -> bool {
    let prefix = if parent.is_empty() {
        String::new()
    } else {
        format!("{parent}::")
    };
    node.starts_with(&prefix) && node != parent && !node[prefix.len()..].contains("::")
}

/// The longest node that prefixes `target` (the crate root, `""`, for `crate::Item`).
fn resolve(target: &[String], nodes: &BTreeSet<String>) -> String {
    (0..=target.len())
        .rev()
        .map(|n| target[..n].join("::"))
        .find(|candidate| nodes.contains(candidate))
        .unwrap_or_default()
}

/// A cycle in `edges`, if there is one, as the list of its nodes.
fn find_cycle(edges: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    #[derive(Clone, Copy, PartialEq)]
    enum Mark {
        Open,
        Done,
    }
    fn visit(
        node: &str,
        edges: &BTreeMap<String, BTreeSet<String>>,
        marks: &mut BTreeMap<String, Mark>,
        stack: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        match marks.get(node) {
            Some(Mark::Done) => return None,
            Some(Mark::Open) => {
                let start = stack.iter().position(|n| n == node).unwrap_or(0);
                let mut cycle = stack[start..].to_vec();
                cycle.push(node.to_string());
                return Some(cycle);
            }
            None => {}
        }
        marks.insert(node.to_string(), Mark::Open);
        stack.push(node.to_string());
        for next in edges.get(node).into_iter().flatten() {
            if let Some(cycle) = visit(next, edges, marks, stack) {
                return Some(cycle);
            }
        }
        stack.pop();
        marks.insert(node.to_string(), Mark::Done);
        None
    }
    let mut marks = BTreeMap::new();
    edges
        .keys()
        .find_map(|node| visit(node, edges, &mut marks, &mut Vec::new()))
}

fn assert_acyclic(name: &str, krate: &Crate) -> BTreeMap<String, BTreeSet<String>> {
    let edges = graph(krate);
    if let Some(cycle) = find_cycle(&edges) {
        let shown: Vec<_> = cycle
            .iter()
            .map(|n| if n.is_empty() { "(crate root)" } else { n })
            .collect();
        panic!("{name}: import cycle {}", shown.join(" → "));
    }
    edges
}

fn layer_of(node: &str) -> usize {
    let first = node.split("::").next().unwrap_or("");
    LIBRARY_LAYERS
        .iter()
        .position(|layer| layer.contains(&first))
        .unwrap_or(LIBRARY_LAYERS.len()) // the crate root, above every layer
}

#[test]
fn the_library_is_layered_and_acyclic() {
    let krate = Crate {
        src: manifest().join("src"),
        node_depth: 2,
    };
    let edges = graph(&krate);
    let mut upward = Vec::new();
    for (from, targets) in &edges {
        for to in targets {
            if layer_of(to) > layer_of(from) {
                upward.push(format!(
                    "{from} → {}",
                    if to.is_empty() { "crate root" } else { to }
                ));
            }
        }
    }
    assert!(
        upward.is_empty(),
        "imports from a higher layer: {upward:#?}"
    );
    assert_acyclic("ctopp", &krate);
    // Each layer named above has its folder or file, so a renamed layer cannot pass unseen.
    for name in LIBRARY_LAYERS.iter().flat_map(|l| l.iter()) {
        let src = manifest().join("src");
        assert!(
            src.join(name).is_dir() || src.join(format!("{name}.rs")).is_file(),
            "layer module {name} missing"
        );
    }
}

#[test]
fn the_front_ends_are_acyclic() {
    for (name, dir) in [
        ("ctopp-cli", "../ctopp-cli/src"),
        ("python", "../../python/src"),
    ] {
        let krate = Crate {
            src: manifest().join(dir),
            node_depth: 1,
        };
        assert_acyclic(name, &krate);
    }
}

#[test]
fn the_checker_finds_a_cycle_and_an_upward_import() {
    let dir = tempfile::tempdir().expect("temporary folder");
    let src = dir.path();
    fs::create_dir_all(src.join("model")).expect("folder");
    fs::write(src.join("lib.rs"), "pub mod model;\npub mod solver;\n").expect("write");
    fs::write(src.join("model/mod.rs"), "pub mod a;\npub mod b;\n").expect("write");
    fs::write(src.join("model/a.rs"), "use crate::model::b::B;\n").expect("write");
    fs::write(
        src.join("model/b.rs"),
        "use crate::model::a::A; // crate::solver\n",
    )
    .expect("write");
    fs::write(src.join("solver.rs"), "use crate::model::a::A;\n").expect("write");
    let krate = Crate {
        src: src.to_path_buf(),
        node_depth: 2,
    };
    assert!(find_cycle(&graph(&krate)).is_some(), "a ↔ b is a cycle");
    fs::write(
        src.join("model/b.rs"),
        "use crate::solver::S; // crate::model::a\n",
    )
    .expect("write");
    fs::write(src.join("solver.rs"), "pub struct S;\n").expect("write");
    let edges = graph(&krate);
    assert!(find_cycle(&edges).is_none(), "the comment is not an import");
    assert!(edges["model::b"].contains("solver"));
    assert!(
        layer_of("solver") > layer_of("model::b"),
        "model → solver goes up"
    );
    fs::write(src.join("model/b.rs"), "use crate::model::B;\n").expect("write");
    assert!(
        find_cycle(&graph(&krate)).is_some(),
        "importing through the parent that declares you is a cycle"
    );
    fs::write(
        src.join("model/b.rs"),
        "use super::B;\nmod tests { use super::*; }\n",
    )
    .expect("write");
    assert!(
        find_cycle(&graph(&krate)).is_some(),
        "so is `super::` from a child"
    );
    fs::write(src.join("model/a.rs"), "pub struct A;\n").expect("write");
    fs::write(
        src.join("model/b.rs"),
        "use super::a::A;\nmod tests { use super::*; }\n",
    )
    .expect("write");
    let edges = graph(&krate);
    assert!(
        edges["model::b"].contains("model::a"),
        "`super::a` is the sibling"
    );
    assert!(
        find_cycle(&edges).is_none(),
        "a test module's `use super::*` is the file itself"
    );
}
