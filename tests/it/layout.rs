//! The library's shape: its modules import each other in one direction only. Read from the
//! sources: an edge a -> b for each `crate::b` in the files of top-level module a, and, inside a
//! folder module, for each `super::b` between its files; test modules are left out.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

fn identifiers_after(text: &str, prefix: &str) -> BTreeSet<String> {
    text.match_indices(prefix)
        .map(|(i, _)| {
            text[i + prefix.len()..]
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect::<String>()
        })
        .filter(|s| !s.is_empty())
        .collect()
}

/// The code of a file: its test module and its comments left out.
fn code_of(text: &str) -> String {
    let code = text
        .find("#[cfg(test)]\nmod tests")
        .map_or(text, |i| &text[..i]);
    code.lines()
        .filter(|l| !l.trim_start().starts_with("//"))
        .collect::<Vec<_>>()
        .join("\n")
}

/// A cycle in `graph`, if any, as the list of its nodes.
fn cycle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        node: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        path: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) -> Option<Vec<String>> {
        if let Some(i) = path.iter().position(|n| n == node) {
            let mut c = path[i..].to_vec();
            c.push(node.to_string());
            return Some(c);
        }
        if done.contains(node) {
            return None;
        }
        path.push(node.to_string());
        for next in graph.get(node).into_iter().flatten() {
            if let Some(c) = visit(next, graph, path, done) {
                return Some(c);
            }
        }
        path.pop();
        done.insert(node.to_string());
        None
    }
    let mut done = BTreeSet::new();
    graph
        .keys()
        .find_map(|n| visit(n, graph, &mut Vec::new(), &mut done))
}

#[test]
fn modules_import_each_other_without_a_circle() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut top: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let mut inner: BTreeMap<String, BTreeMap<String, BTreeSet<String>>> = BTreeMap::new();
    let mut visit = |path: &Path, module: &str, file: Option<&str>| {
        let text = std::fs::read_to_string(path).unwrap();
        let code = code_of(&text);
        let code = code.as_str();
        let deps = top.entry(module.to_string()).or_default();
        deps.extend(
            identifiers_after(code, "crate::")
                .into_iter()
                .filter(|d| d != module),
        );
        if let Some(file) = file {
            inner
                .entry(module.to_string())
                .or_default()
                .entry(file.to_string())
                .or_default()
                .extend(
                    identifiers_after(code, "super::")
                        .into_iter()
                        .filter(|d| d != file),
                );
        }
    };
    for entry in std::fs::read_dir(&src).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        if name == "main" || name == "lib" || name == "cli" {
            continue;
        }
        if path.is_dir() {
            for f in std::fs::read_dir(&path).unwrap() {
                let f = f.unwrap().path();
                if f.extension().is_some_and(|e| e == "rs") {
                    let stem = f.file_stem().unwrap().to_string_lossy().into_owned();
                    visit(&f, &name, (stem != "mod").then_some(stem.as_str()));
                }
            }
        } else if path.extension().is_some_and(|e| e == "rs") {
            visit(&path, &name, None);
        }
    }
    assert!(top.len() >= 10 && top.contains_key("sim") && top["sim"].contains("scene"));
    let known: BTreeSet<String> = top.keys().cloned().collect();
    for deps in top.values_mut() {
        deps.retain(|d| known.contains(d));
    }
    assert_eq!(cycle(&top), None, "top-level modules");
    for (module, files) in &inner {
        assert_eq!(cycle(files), None, "inside {module}");
    }
    // The check itself finds a circle when there is one.
    let mut circle = BTreeMap::new();
    circle.insert("a".to_string(), BTreeSet::from(["b".to_string()]));
    circle.insert("b".to_string(), BTreeSet::from(["a".to_string()]));
    assert!(cycle(&circle).is_some());
}

#[test]
fn all_drawing_lives_in_draw_which_imports_only_the_error_type() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    for entry in std::fs::read_dir(src.join("util/draw")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "rs") {
            let code = code_of(&std::fs::read_to_string(&path).unwrap());
            let deps = identifiers_after(&code, "crate::util::");
            assert!(
                identifiers_after(&code, "crate::")
                    .iter()
                    .all(|d| d == "util")
                    && deps.iter().all(|d| d == "error"),
                "{} imports {deps:?}",
                path.display()
            );
        }
    }
    // Nobody else links the plotting library, and the hand-written raster font is gone.
    for module in ["glyphs.rs", "charts.rs", "plot.rs"] {
        assert!(!src.join(module).exists(), "{module} is back");
    }
    let mut stack = vec![src.clone()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                if !path.ends_with("draw") {
                    stack.push(path);
                }
            } else if path.extension().is_some_and(|e| e == "rs") {
                let text = std::fs::read_to_string(&path).unwrap();
                assert!(
                    !text.contains("plotters::"),
                    "{} uses plotters",
                    path.display()
                );
            }
        }
    }
}
