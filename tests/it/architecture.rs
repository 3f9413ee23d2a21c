//! The layer order of `src/` (README, "Architecture"): a module may use only
//! what is upstream of it. This test reads every `crate::…` path in `src/`
//! (in `use` lines and inline, test code included) and fails on a path that
//! points downstream or into a module that is not in the table, and on an
//! import cycle between the files of one module.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The layers, upstream first. A top-level module may use the modules of
/// earlier layers and its own files; modules of one layer never use each other.
const LAYERS: &[&[&str]] = &[
    &["util", "scheme"],
    &["observe"],
    &["scenario"],
    &["error"],
    &["model"],
    &["bound"],
    &["plan"],
    &["evaluate"],
    &["decision"],
    &["optimize"],
    &["planner"],
    &["mission"],
    &["link"],
    &["flight"],
    &["figures"],
    &["service"],
    &["app"],
];

fn layer_of(module: &str) -> Option<usize> {
    LAYERS.iter().position(|l| l.contains(&module))
}

/// A source file as the checker sees it: its module path (`["optimize",
/// "p2", "slots"]` for `src/optimize/p2/slots.rs`; `[]` for `lib.rs`) and its
/// text without comments.
struct Source {
    rel: String,
    module: Vec<String>,
    is_dir_module: bool,
    code: String,
}

fn module_path(rel: &str) -> (Vec<String>, bool) {
    let stem = rel.strip_suffix(".rs").unwrap_or(rel);
    let mut parts: Vec<String> = stem.split('/').map(str::to_string).collect();
    let dir = matches!(
        parts.last().map(String::as_str),
        Some("mod" | "lib" | "main")
    );
    if dir {
        parts.pop();
    }
    (parts, dir)
}

fn strip_comments(code: &str) -> String {
    code.lines()
        .map(|l| match l.find("//") {
            // A `//` inside a string literal (a URL) keeps the line; the
            // paths the checker looks for never contain one.
            Some(i) if !l[..i].contains('"') => &l[..i],
            _ => l,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

fn read_sources(dir: &Path) -> Vec<Source> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).expect("read src") {
            let p: PathBuf = entry.expect("dir entry").path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|e| e == "rs") {
                let rel = p
                    .strip_prefix(dir)
                    .unwrap()
                    .to_string_lossy()
                    .replace('\\', "/");
                let (module, is_dir_module) = module_path(&rel);
                let code = strip_comments(&std::fs::read_to_string(&p).expect("read file"));
                out.push(Source {
                    rel,
                    module,
                    is_dir_module,
                    code,
                });
            }
        }
    }
    out.sort_by(|a, b| a.rel.cmp(&b.rel));
    out
}

/// Expands a `use` tree (`a::{b::C, d}`) into its paths.
fn expand(prefix: &[String], tree: &str, out: &mut Vec<Vec<String>>) {
    let mut depth = 0;
    let mut cur = String::new();
    let mut items = Vec::new();
    for ch in tree.chars().chain(std::iter::once(',')) {
        match ch {
            '{' => depth += 1,
            '}' => depth -= 1,
            _ => {}
        }
        if ch == ',' && depth == 0 {
            items.push(std::mem::take(&mut cur));
        } else {
            cur.push(ch);
        }
    }
    for item in items {
        let t = item.trim();
        if t.is_empty() {
            continue;
        }
        if let Some(open) = t.find('{') {
            let head: Vec<String> = t[..open]
                .split("::")
                .filter(|s| !s.is_empty())
                .map(str::to_string)
                .collect();
            let inner = &t[open + 1..t.rfind('}').unwrap_or(t.len())];
            let mut p = prefix.to_vec();
            p.extend(head);
            expand(&p, inner, out);
        } else {
            let mut p = prefix.to_vec();
            let body = t.split(" as ").next().unwrap_or(t);
            p.extend(
                body.split("::")
                    .filter(|s| !s.is_empty())
                    .map(str::to_string),
            );
            out.push(p);
        }
    }
}

/// Every path of `crate::`, `super::` and `self::` that `src` names, made
/// absolute (without the leading `crate`).
fn paths_of(src: &Source) -> Vec<Vec<String>> {
    // `self` is the file's own module; `super` its parent.
    let base: Vec<String> = src.module.clone();
    let absolute = |path: &[String]| -> Option<Vec<String>> {
        match path.first().map(String::as_str) {
            Some("crate") => Some(path[1..].to_vec()),
            Some("self") => Some(base.iter().chain(&path[1..]).cloned().collect()),
            Some("super") => {
                let mut parts = base.clone();
                let mut rest = path;
                while rest.first().map(String::as_str) == Some("super") {
                    parts.pop();
                    rest = &rest[1..];
                }
                Some(parts.into_iter().chain(rest.iter().cloned()).collect())
            }
            _ => None,
        }
    };
    let mut out = Vec::new();
    // Inline test modules (`#[cfg(test)] mod tests { use super::*; … }`) sit
    // one module deeper than the file: their `crate::` paths are checked as
    // the file's, their `super::` paths stay inside the file's module.
    let (main_code, test_code) = match src.code.find("#[cfg(test)]") {
        Some(i) => src.code.split_at(i),
        None => (src.code.as_str(), ""),
    };
    collect(main_code, true, &absolute, &mut out);
    collect(test_code, false, &absolute, &mut out);
    out
}

/// The absolute paths of `code` (`use` trees and inline paths) into `out`;
/// `super::` and `self::` paths only when `relative` (see [`paths_of`]).
fn collect(
    code: &str,
    relative: bool,
    absolute: &dyn Fn(&[String]) -> Option<Vec<String>>,
    out: &mut Vec<Vec<String>>,
) {
    let absolute = |path: &[String]| -> Option<Vec<String>> {
        match path.first().map(String::as_str) {
            Some("crate") => absolute(path),
            _ if relative => absolute(path),
            _ => None,
        }
    };
    // `use` statements (possibly over several lines).
    let mut rest = code;
    let mut outside_use = String::new();
    while let Some(i) = find_word(rest, "use") {
        outside_use.push_str(&rest[..i]);
        let after = &rest[i + 3..];
        let end = after.find(';').unwrap_or(after.len());
        let tree: String = after[..end]
            .chars()
            .filter(|c| !c.is_whitespace())
            .collect();
        let mut paths = Vec::new();
        expand(&[], &tree, &mut paths);
        out.extend(paths.iter().filter_map(|p| absolute(p)));
        rest = &after[(end + 1).min(after.len())..];
    }
    outside_use.push_str(rest);
    // Inline paths: crate::a::b, super::x.
    for key in ["crate::", "super::"] {
        let mut s = outside_use.as_str();
        while let Some(i) = s.find(key) {
            let word_start = i == 0 || !is_ident(s[..i].chars().last().unwrap());
            let tail = &s[i..];
            let len = tail
                .find(|c: char| !(is_ident(c) || c == ':'))
                .unwrap_or(tail.len());
            if word_start {
                let path: Vec<String> = tail[..len]
                    .split("::")
                    .filter(|x| !x.is_empty())
                    .map(str::to_string)
                    .collect();
                out.extend(absolute(&path));
            }
            s = &s[i + key.len()..];
        }
    }
}

fn is_ident(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// The byte offset of the keyword `word` (not part of a longer identifier).
fn find_word(s: &str, word: &str) -> Option<usize> {
    let mut from = 0;
    while let Some(i) = s[from..].find(word) {
        let at = from + i;
        let before = s[..at].chars().last();
        let after = s[at + word.len()..].chars().next();
        if before.is_none_or(|c| !is_ident(c)) && after.is_some_and(char::is_whitespace) {
            return Some(at);
        }
        from = at + word.len();
    }
    None
}

/// The file a module path resolves to (its longest prefix that is a file).
fn resolve<'a>(files: &'a BTreeMap<Vec<String>, String>, path: &[String]) -> Option<&'a String> {
    (0..=path.len())
        .rev()
        .find_map(|i| files.get(&path[..i].to_vec()))
}

/// What is wrong with the sources: downstream or unknown uses, and cycles
/// between files.
fn check(sources: &[Source]) -> Vec<String> {
    let mut problems = Vec::new();
    let files: BTreeMap<Vec<String>, String> = sources
        .iter()
        .filter(|s| s.rel != "main.rs")
        .map(|s| (s.module.clone(), s.rel.clone()))
        .collect();
    let mut edges: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for src in sources {
        let Some(own) = src.module.first() else {
            continue; // lib.rs / main.rs declare the modules
        };
        let own_layer = layer_of(own);
        if own_layer.is_none() {
            problems.push(format!(
                "{}: module `{own}` is not in the layer table",
                src.rel
            ));
            continue;
        }
        for path in paths_of(src) {
            let Some(first) = path.first() else { continue };
            if first == own {
                if let Some(target) = resolve(&files, &path) {
                    let ancestor = src.is_dir_module
                        && files
                            .iter()
                            .any(|(m, f)| f == target && m.starts_with(&src.module));
                    if target != &src.rel && !ancestor {
                        edges
                            .entry(src.rel.clone())
                            .or_default()
                            .insert(target.clone());
                    }
                }
                continue;
            }
            match layer_of(first) {
                None => problems.push(format!(
                    "{}: `crate::{}` is not a module of the layer table (use its module path)",
                    src.rel,
                    path.join("::")
                )),
                Some(l) if Some(l) >= own_layer => problems.push(format!(
                    "{}: `crate::{}` points downstream or sideways ({own} is layer {}, {first} layer {l})",
                    src.rel,
                    path.join("::"),
                    own_layer.unwrap()
                )),
                Some(_) => {}
            }
        }
    }
    problems.extend(cycles(&edges));
    problems
}

/// Import cycles between files (depth-first search for back edges).
fn cycles(edges: &BTreeMap<String, BTreeSet<String>>) -> Vec<String> {
    fn visit(
        v: &str,
        edges: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        stack: &mut Vec<String>,
        out: &mut Vec<String>,
    ) {
        state.insert(v.to_string(), 1);
        stack.push(v.to_string());
        for w in edges.get(v).into_iter().flatten() {
            match state.get(w.as_str()).copied().unwrap_or(0) {
                0 => visit(w, edges, state, stack, out),
                1 => {
                    let from = stack.iter().position(|s| s == w).unwrap_or(0);
                    out.push(format!(
                        "import cycle: {} -> {w}",
                        stack[from..].join(" -> ")
                    ));
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(v.to_string(), 2);
    }
    let mut state = BTreeMap::new();
    let mut out = Vec::new();
    for v in edges.keys() {
        if !state.contains_key(v.as_str()) {
            visit(v, edges, &mut state, &mut Vec::new(), &mut out);
        }
    }
    out
}

#[test]
fn src_follows_the_layer_order() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let problems = check(&read_sources(&src));
    assert!(
        problems.is_empty(),
        "layer order broken:\n{}",
        problems.join("\n")
    );
}

fn source(rel: &str, code: &str) -> Source {
    let (module, is_dir_module) = module_path(rel);
    Source {
        rel: rel.into(),
        module,
        is_dir_module,
        code: strip_comments(code),
    }
}

#[test]
fn the_checker_finds_upward_imports_unknown_modules_and_cycles() {
    let sources = vec![
        source("lib.rs", "pub mod optimize;\npub mod planner;"),
        // optimize (layer 8) using planner (layer 9): upward.
        source("optimize/mod.rs", "pub mod a;\npub mod b;"),
        source(
            "optimize/a.rs",
            "use crate::{model::CVec, planner::plan};\nuse super::b::X;",
        ),
        // a.rs -> b.rs -> a.rs: a cycle inside one module.
        source("optimize/b.rs", "pub struct X; fn f() { super::a::g(); }"),
        // an inline path to an unknown module.
        source("planner/mod.rs", "fn f() { crate::cli::run(); }"),
    ];
    let problems = check(&sources);
    assert!(
        problems
            .iter()
            .any(|p| p.starts_with("optimize/a.rs: `crate::planner::plan` points downstream")),
        "{problems:?}"
    );
    assert!(
        problems
            .iter()
            .any(|p| p.starts_with("planner/mod.rs: `crate::cli::run` is not a module")),
        "{problems:?}"
    );
    assert!(
        problems
            .iter()
            .any(|p| p.contains("import cycle: optimize/a.rs -> optimize/b.rs -> optimize/a.rs")),
        "{problems:?}"
    );
    // model (layer 3) is upstream of optimize: no complaint about it.
    assert!(
        !problems.iter().any(|p| p.contains("crate::model")),
        "{problems:?}"
    );
    assert_eq!(problems.len(), 3, "{problems:?}");
}
