//! The layers point one way. Across crates the compiler keeps them so: `arcmath` (the
//! spec-free mathematics) cannot name `synth`, and `linalg` neither. Inside a crate it does
//! not, so this test reads every `crate::` path in each crate's sources (comment lines
//! aside) and fails on any cycle between its top-level modules, printing the cycle and
//! where each of its edges is used.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

type Graph = BTreeMap<String, BTreeMap<String, Vec<String>>>;

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The top-level modules a line names through `crate::`, also inside `crate::{a, b::c}`.
fn named(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = line;
    while let Some(at) = rest.find("crate::") {
        rest = &rest[at + "crate::".len()..];
        if let Some(group) = rest.strip_prefix('{') {
            let end = group.find('}').unwrap_or(group.len());
            for item in group[..end].split(',') {
                let head = item.trim().split("::").next().unwrap_or("");
                out.push(head.to_string());
            }
        } else {
            let end = rest
                .find(|c: char| !(c.is_alphanumeric() || c == '_'))
                .unwrap_or(rest.len());
            out.push(rest[..end].to_string());
        }
    }
    out
}

/// Module `a` uses module `b` at the listed places.
fn graph(src: &Path) -> Graph {
    let mut files = Vec::new();
    sources(src, &mut files);
    files.sort();
    let top = |p: &Path| {
        let rel = p.strip_prefix(src).unwrap();
        let first = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy();
        first.trim_end_matches(".rs").to_string()
    };
    let modules: BTreeSet<String> = files.iter().map(|p| top(p)).collect();
    let mut g = Graph::new();
    for file in &files {
        let from = top(file);
        if from == "lib" || from == "main" {
            continue;
        }
        let text = std::fs::read_to_string(file).unwrap();
        for (n, line) in text.lines().enumerate() {
            if line.trim_start().starts_with("//") {
                continue;
            }
            for to in named(line) {
                if to != from && modules.contains(&to) && to != "lib" {
                    let at = format!("{}:{}", file.display(), n + 1);
                    g.entry(from.clone())
                        .or_default()
                        .entry(to)
                        .or_default()
                        .push(at);
                }
            }
        }
    }
    g
}

/// A cycle through `start`, if any (depth-first search).
fn cycle(g: &Graph, start: &str) -> Option<Vec<String>> {
    fn walk(g: &Graph, path: &mut Vec<String>, seen: &mut BTreeSet<String>, start: &str) -> bool {
        let here = path.last().unwrap().clone();
        for next in g
            .get(&here)
            .map(|m| m.keys().cloned().collect::<Vec<_>>())
            .unwrap_or_default()
        {
            if next == start {
                path.push(next);
                return true;
            }
            if seen.insert(next.clone()) {
                path.push(next);
                if walk(g, path, seen, start) {
                    return true;
                }
                path.pop();
            }
        }
        false
    }
    let mut path = vec![start.to_string()];
    walk(g, &mut path, &mut BTreeSet::new(), start).then_some(path)
}

fn assert_acyclic(krate: &str) {
    let src = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(krate)
        .join("src");
    let g = graph(&src);
    assert!(
        g.len() >= 5,
        "{krate}: too few modules read from {}",
        src.display()
    );
    for start in g.keys() {
        if let Some(c) = cycle(&g, start) {
            let edges: Vec<String> = c
                .windows(2)
                .map(|w| format!("  {} -> {}: {}", w[0], w[1], g[&w[0]][&w[1]].join(", ")))
                .collect();
            panic!(
                "{krate}'s modules form a cycle {}:\n{}\nmove what both sides need below them",
                c.join(" -> "),
                edges.join("\n")
            );
        }
    }
}

#[test]
fn synth_modules_form_no_cycle() {
    assert_acyclic("synth");
}

#[test]
fn arcmath_modules_form_no_cycle() {
    assert_acyclic("math");
}

/// The reader itself: a cycle written into a scratch crate is found.
#[test]
fn a_cycle_is_found() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path();
    std::fs::write(
        src.join("a.rs"),
        "use crate::b::X;\n// crate::c is only a comment\n",
    )
    .unwrap();
    std::fs::write(src.join("b.rs"), "use crate::{c::Y, mat3};\n").unwrap();
    std::fs::write(src.join("c.rs"), "fn f() { crate::a::g() }\n").unwrap();
    std::fs::write(src.join("d.rs"), "use crate::a::Z;\n").unwrap();
    let g = graph(src);
    assert_eq!(
        cycle(&g, "a"),
        Some(vec!["a".into(), "b".into(), "c".into(), "a".into()])
    );
    assert_eq!(cycle(&g, "d"), None);
    std::fs::write(src.join("c.rs"), "fn f() {}\n").unwrap();
    assert_eq!(cycle(&graph(src), "a"), None);
}
