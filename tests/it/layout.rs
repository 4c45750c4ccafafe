//! The source's shape: modules import each other in one direction only, at every level (the
//! library's stages, each folder's files, the binary's command line), and no file is long. Read
//! from the sources: every `crate::`, `super::` and `self::` path of a module's code (its test
//! module and comments left out), each resolved to the module it names; inside a folder module,
//! an edge a -> b between two of its children when a file under a names b (directly, or an item
//! the folder's `mod.rs` re-exports from b). A child naming its own folder's items is how Rust
//! nests, and is not an edge.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The longest a source file may be, lines.
const MAX_FILE_LINES: usize = 600;
/// The most entries `src/` may hold besides `lib.rs` and `main.rs`.
const MAX_TOP_LEVEL: usize = 12;
/// The binary's folder: the command tree and each command's run (issue 45).
const MAX_CLI_LINES: usize = 1500;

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

/// Every path `code` names after one of the prefixes `crate`, `super` or `self`, as its
/// segments with the prefix first (`super` repeated as written); brace groups are expanded
/// (`crate::{a::b, c}` names `crate::a::b` and `crate::c`).
fn paths_in(code: &str) -> Vec<Vec<String>> {
    let chars: Vec<char> = code.chars().collect();
    let mut out = Vec::new();
    let ident_at = |i: usize| -> (String, usize) {
        let mut j = i;
        while j < chars.len() && (chars[j].is_ascii_alphanumeric() || chars[j] == '_') {
            j += 1;
        }
        (chars[i..j].iter().collect(), j)
    };
    // Reads a path starting at `i` (after `prefix`), pushing every path it names.
    fn read(
        chars: &[char],
        mut i: usize,
        prefix: Vec<String>,
        out: &mut Vec<Vec<String>>,
        ident_at: &dyn Fn(usize) -> (String, usize),
    ) -> usize {
        let mut path = prefix;
        loop {
            while i < chars.len() && chars[i].is_whitespace() {
                i += 1;
            }
            if i + 1 < chars.len() && chars[i] == ':' && chars[i + 1] == ':' {
                i += 2;
                while i < chars.len() && chars[i].is_whitespace() {
                    i += 1;
                }
                if i < chars.len() && chars[i] == '{' {
                    i += 1;
                    loop {
                        while i < chars.len() && (chars[i].is_whitespace() || chars[i] == ',') {
                            i += 1;
                        }
                        if i >= chars.len() || chars[i] == '}' {
                            out.push(path.clone());
                            return i + 1;
                        }
                        let (first, j) = ident_at(i);
                        if first.is_empty() {
                            // `*` or something else: the group names its parent.
                            i += 1;
                            continue;
                        }
                        let mut inner = path.clone();
                        inner.push(first);
                        i = read(chars, j, inner, out, ident_at);
                    }
                }
                let (next, j) = ident_at(i);
                if next.is_empty() {
                    break;
                }
                path.push(next);
                i = j;
            } else {
                break;
            }
        }
        out.push(path);
        i
    }
    let mut i = 0;
    while i < chars.len() {
        let boundary = i == 0 || !(chars[i - 1].is_ascii_alphanumeric() || chars[i - 1] == '_');
        if boundary && chars[i].is_ascii_alphabetic() {
            let (word, j) = ident_at(i);
            if matches!(word.as_str(), "crate" | "super" | "self") {
                let mut prefix = vec![word];
                let mut k = j;
                // `super::super::...`
                while chars
                    .get(k..k + 7)
                    .is_some_and(|s| s.iter().collect::<String>() == "::super")
                {
                    prefix.push("super".to_string());
                    k += 7;
                }
                i = read(&chars, k, prefix, &mut out, &ident_at);
                continue;
            }
            i = j;
            continue;
        }
        i += 1;
    }
    out
}

/// One crate's modules: each module's path from the crate root (`[]` for the root) and its code.
struct Tree {
    modules: BTreeMap<Vec<String>, String>,
    /// Items each folder's `mod.rs` re-exports, by name, with the child they come from.
    reexports: BTreeMap<Vec<String>, BTreeMap<String, String>>,
}

fn module_path(relative: &Path) -> Vec<String> {
    let mut parts: Vec<String> = relative
        .iter()
        .map(|p| p.to_string_lossy().into_owned())
        .collect();
    let last = parts.pop().unwrap();
    let stem = last.trim_end_matches(".rs");
    if !matches!(stem, "mod" | "lib" | "main") {
        parts.push(stem.to_string());
    }
    parts
}

/// The `.rs` files under `dir`, recursively, sorted.
fn rust_files(dir: &Path) -> Vec<PathBuf> {
    let mut files = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                files.push(path);
            }
        }
    }
    files.sort();
    files
}

fn tree(src: &Path, files: &[PathBuf]) -> Tree {
    let mut modules = BTreeMap::new();
    let mut reexports: BTreeMap<Vec<String>, BTreeMap<String, String>> = BTreeMap::new();
    for file in files {
        let path = module_path(file.strip_prefix(src).unwrap());
        let code = code_of(&std::fs::read_to_string(file).unwrap());
        let stem = file.file_stem().unwrap().to_string_lossy();
        if matches!(stem.as_ref(), "mod" | "lib" | "main") {
            let names = reexports.entry(path.clone()).or_default();
            for stmt in code.split(';') {
                let stmt = stmt.trim();
                let Some(rest) = stmt.strip_prefix("pub use ") else {
                    continue;
                };
                let child: String = rest
                    .chars()
                    .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                    .collect();
                for word in rest[child.len()..]
                    .split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                    .filter(|w| !w.is_empty())
                {
                    names.insert(word.to_string(), child.clone());
                }
            }
        }
        modules.insert(path, code);
    }
    Tree { modules, reexports }
}

impl Tree {
    /// What `segments` (as written in module `from`, prefix first) names, from the crate root.
    fn resolve(&self, from: &[String], segments: &[String], is_folder: bool) -> Vec<String> {
        let mut base: Vec<String> = match segments[0].as_str() {
            "crate" => Vec::new(),
            _ if is_folder => from.to_vec(),
            _ => from[..from.len().saturating_sub(1)].to_vec(),
        };
        let mut rest = &segments[1..];
        if segments[0] == "self" {
            base = from.to_vec();
        } else if segments[0] == "super" {
            // the first `super` is taken above for a file; a folder's `mod.rs` goes up one more
            if is_folder {
                base.pop();
            }
            while rest.first().is_some_and(|s| s == "super") {
                base.pop();
                rest = &rest[1..];
            }
        }
        base.extend(rest.iter().cloned());
        base
    }

    fn is_folder(&self, path: &[String]) -> bool {
        self.modules
            .keys()
            .any(|k| k.len() > path.len() && k.starts_with(path))
    }

    /// For every folder module, the edges between its children.
    fn edges(&self) -> BTreeMap<Vec<String>, BTreeMap<String, BTreeSet<String>>> {
        let mut graphs: BTreeMap<Vec<String>, BTreeMap<String, BTreeSet<String>>> = BTreeMap::new();
        for (from, code) in &self.modules {
            let folder = self.is_folder(from);
            for segments in paths_in(code) {
                let target = self.resolve(from, &segments, folder);
                // the deepest common folder of `from` and `target`, and the children under it
                let common = from.iter().zip(&target).take_while(|(a, b)| a == b).count();
                if common >= from.len() || common >= target.len() {
                    continue; // a module naming itself, its folder, or inside itself
                }
                let parent = &from[..common];
                let a = from[common].clone();
                let mut b = target[common].clone();
                if !self.modules.contains_key(&target[..=common]) {
                    // an item of the folder itself: where its `mod.rs` takes it from
                    match self.reexports.get(parent).and_then(|r| r.get(&b)) {
                        Some(child) => b = child.clone(),
                        None => continue,
                    }
                }
                if a != b {
                    graphs
                        .entry(parent.to_vec())
                        .or_default()
                        .entry(a)
                        .or_default()
                        .insert(b);
                }
            }
        }
        graphs
    }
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

/// The library's tree (`lib.rs` and every module but the binary's) and the binary's
/// (`main.rs` and `cli/`).
fn trees() -> (Tree, Tree) {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let all = rust_files(&src);
    let is_bin = |f: &&PathBuf| f.ends_with("main.rs") || f.starts_with(src.join("cli"));
    let bin: Vec<PathBuf> = all.iter().filter(is_bin).cloned().collect();
    let lib: Vec<PathBuf> = all.iter().filter(|f| !is_bin(f)).cloned().collect();
    (tree(&src, &lib), tree(&src, &bin))
}

#[test]
fn paths_are_read_and_resolved_as_rust_does() {
    let code = "use crate::{a::b, c::{d, e::f}};\nlet x = super::super::g::h(1);\nself::i::j;";
    let paths = paths_in(code);
    let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    for p in [
        s(&["crate", "a", "b"]),
        s(&["crate", "c", "d"]),
        s(&["crate", "c", "e", "f"]),
        s(&["super", "super", "g", "h"]),
        s(&["self", "i", "j"]),
    ] {
        assert!(paths.contains(&p), "{p:?} not in {paths:?}");
    }
    let (lib, _) = trees();
    // In src/sim/trial.rs, `super::world` is src/sim/world.rs; in src/sim/mod.rs, `self::x` is
    // inside sim and `super::x` at the root.
    let trial = s(&["sim", "trial"]);
    assert_eq!(
        lib.resolve(&trial, &s(&["super", "world"]), false),
        s(&["sim", "world"])
    );
    let sim = s(&["sim"]);
    assert_eq!(
        lib.resolve(&sim, &s(&["self", "trial"]), true),
        s(&["sim", "trial"])
    );
    assert_eq!(
        lib.resolve(&sim, &s(&["super", "scene"]), true),
        s(&["scene"])
    );
}

#[test]
fn modules_import_each_other_without_a_circle_at_any_level() {
    let (lib, bin) = trees();
    let lib_edges = lib.edges();
    // The reading finds what is there: the simulator takes scenes, the runs take the simulator,
    // and inside the simulator the trial takes the world.
    let root = &lib_edges[&Vec::new()];
    assert!(root["sim"].contains("scene") && root["runs"].contains("sim"));
    assert!(lib_edges[&vec!["sim".to_string()]]["trial"].contains("world"));
    assert!(
        bin.modules
            .contains_key(&vec!["cli".to_string(), "batch".to_string()])
    );
    for (name, edges) in [("library", lib_edges), ("binary", bin.edges())] {
        for (folder, graph) in &edges {
            assert_eq!(cycle(graph), None, "{name}, inside `{}`", folder.join("::"));
        }
    }
    // The check itself finds a circle when there is one.
    let mut circle = BTreeMap::new();
    circle.insert("a".to_string(), BTreeSet::from(["b".to_string()]));
    circle.insert("b".to_string(), BTreeSet::from(["a".to_string()]));
    assert!(cycle(&circle).is_some());
}

#[test]
fn no_source_file_is_long_and_the_top_level_is_a_handful() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let long: Vec<String> = rust_files(&src)
        .iter()
        .filter_map(|f| {
            let lines = std::fs::read_to_string(f).unwrap().lines().count();
            (lines > MAX_FILE_LINES).then(|| format!("{} ({lines} lines)", f.display()))
        })
        .collect();
    assert!(long.is_empty(), "over {MAX_FILE_LINES} lines: {long:?}");
    let top: Vec<String> = std::fs::read_dir(&src)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != "lib.rs" && n != "main.rs")
        .collect();
    assert!(top.len() <= MAX_TOP_LEVEL, "src/ holds {top:?}");
}

#[test]
fn the_binary_holds_the_command_tree_and_no_flag_group() {
    let cli = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/cli");
    let mut lines = 0;
    for file in rust_files(&cli) {
        let text = std::fs::read_to_string(&file).unwrap();
        lines += text.lines().count();
        // Flag groups live in the library (runs::flags and beside what reads them); the binary
        // declares only the command tree in mod.rs.
        let groups = text.matches("derive(clap::Args").count();
        assert_eq!(groups, 0, "{} declares flags", file.display());
        if file.file_name().unwrap() != "mod.rs" {
            assert!(!text.contains("Subcommand"), "{}", file.display());
        }
    }
    assert!(lines <= MAX_CLI_LINES, "src/cli is {lines} lines");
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
