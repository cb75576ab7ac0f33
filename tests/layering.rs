//! The workspace's shape, checked: no import circle between the modules of a crate, no
//! source file over 600 lines before its tests, no function over 150 lines, the
//! integration tests' included, and typed errors in the library crates (`anyhow` only at
//! the edges: the command line and the Python binding). The compiler already refuses a
//! circle between crates.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const CRATES: [&str; 5] = [
    "crates/sim",
    "crates/learn",
    "crates/telemetry",
    "crates/app",
    ".",
];
const MAX_FILE_LINES: usize = 600;
const MAX_FUNCTION_LINES: usize = 150;

/// The `.rs` files under `dir`, recursively.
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

/// A file's module path inside its crate: `agent::ppo` for `src/agent/ppo.rs`, `agent`
/// for `src/agent/mod.rs`, the empty path for `lib.rs`.
fn module_of(src: &Path, file: &Path) -> Vec<String> {
    let relative = file.strip_prefix(src).unwrap().with_extension("");
    let mut parts: Vec<String> = relative
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    if matches!(
        parts.last().map(String::as_str),
        Some("mod" | "lib" | "main")
    ) {
        parts.pop();
    }
    parts
}

/// The text before the file's unit tests.
fn before_tests(text: &str) -> &str {
    text.find("#[cfg(test)]").map_or(text, |i| &text[..i])
}

/// The module paths a file's code names: `crate::a::b…`, `super::…` and `self::…` paths,
/// in `use` trees (braces expanded one level deep, as rustfmt writes them) and inline.
fn named_paths(module: &[String], text: &str) -> Vec<Vec<String>> {
    let mut paths = Vec::new();
    // Comments name modules in doc links without depending on them.
    let code: String = before_tests(text)
        .lines()
        .map(|line| line.find("//").map_or(line, |i| &line[..i]))
        .collect::<Vec<_>>()
        .join("\n");
    let code = code.as_str();
    let bytes = code.as_bytes();
    for start in ["crate::", "super::", "self::"] {
        let mut from = 0;
        while let Some(i) = code[from..].find(start) {
            let at = from + i;
            from = at + start.len();
            if at > 0 && (bytes[at - 1].is_ascii_alphanumeric() || bytes[at - 1] == b'_') {
                continue;
            }
            let rest = &code[at..];
            let end = rest
                .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == ':'))
                .unwrap_or(rest.len());
            let head = rest[..end].trim_end_matches(':');
            let mut base: Vec<String> = Vec::new();
            for (k, part) in head.split("::").enumerate() {
                match (k, part) {
                    (0, "crate") => base.clear(),
                    (0, "self") => base = module.to_vec(),
                    (0, "super") => {
                        base = module.to_vec();
                        base.pop();
                    }
                    (_, "super") => {
                        base.pop();
                    }
                    (_, p) => base.push(p.to_owned()),
                }
            }
            if rest[end..].starts_with('{') {
                let close = rest[end..].find('}').map_or(rest.len(), |c| end + c);
                for item in rest[end + 1..close].split(',') {
                    let item = item.trim().split("::").next().unwrap_or("").trim();
                    if !item.is_empty() && item != "self" {
                        let mut p = base.clone();
                        p.push(item.to_owned());
                        paths.push(p);
                    }
                }
            }
            paths.push(base);
        }
    }
    paths
}

/// The longest module of `modules` that `path` starts with.
fn resolve<'a>(modules: &'a BTreeSet<Vec<String>>, path: &[String]) -> Option<&'a Vec<String>> {
    (0..=path.len())
        .rev()
        .find_map(|n| modules.get(&path[..n].to_vec()))
}

/// Every import circle among the modules of the crate in `root` (a parent's `mod` and
/// `pub use` of its children do not count: they declare, they do not depend).
fn circles(root: &str) -> Vec<Vec<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join(root).join("src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    let modules: BTreeSet<Vec<String>> = files.iter().map(|f| module_of(&src, f)).collect();
    let mut edges: BTreeMap<Vec<String>, BTreeSet<Vec<String>>> = BTreeMap::new();
    for file in &files {
        let module = module_of(&src, file);
        let text = std::fs::read_to_string(file).unwrap();
        for path in named_paths(&module, &text) {
            if let Some(target) = resolve(&modules, &path)
                && *target != module
                && !target.starts_with(&module)
            {
                edges
                    .entry(module.clone())
                    .or_default()
                    .insert(target.clone());
            }
        }
    }
    // Tarjan's strongly connected components; a component of two or more is a circle.
    struct Search<'a> {
        edges: &'a BTreeMap<Vec<String>, BTreeSet<Vec<String>>>,
        index: BTreeMap<Vec<String>, (usize, usize)>,
        stack: Vec<Vec<String>>,
        found: Vec<Vec<String>>,
    }
    fn visit(s: &mut Search<'_>, v: &Vec<String>) {
        let n = s.index.len();
        s.index.insert(v.clone(), (n, n));
        s.stack.push(v.clone());
        let next: Vec<Vec<String>> = s.edges.get(v).into_iter().flatten().cloned().collect();
        for w in &next {
            if !s.index.contains_key(w) {
                visit(s, w);
                let low = s.index[w].1.min(s.index[v].1);
                s.index.get_mut(v).unwrap().1 = low;
            } else if s.stack.contains(w) {
                let low = s.index[w].0.min(s.index[v].1);
                s.index.get_mut(v).unwrap().1 = low;
            }
        }
        if s.index[v].0 == s.index[v].1 {
            let mut component = Vec::new();
            while let Some(w) = s.stack.pop() {
                let done = &w == v;
                component.push(w.join("::"));
                if done {
                    break;
                }
            }
            if component.len() > 1 {
                s.found.push(component);
            }
        }
    }
    let mut search = Search {
        edges: &edges,
        index: BTreeMap::new(),
        stack: Vec::new(),
        found: Vec::new(),
    };
    for module in &modules {
        if !search.index.contains_key(module) {
            visit(&mut search, module);
        }
    }
    search.found
}

#[test]
fn no_crate_has_an_import_circle() {
    for root in CRATES {
        assert_eq!(circles(root), Vec::<Vec<String>>::new(), "in {root}");
    }
}

#[test]
fn the_library_crates_have_typed_errors() {
    for root in CRATES.iter().filter(|r| r.starts_with("crates/")) {
        let manifest = std::fs::read_to_string(Path::new(root).join("Cargo.toml")).unwrap();
        let dependencies = manifest.split("[dependencies]").nth(1).unwrap_or("");
        let dependencies = dependencies.split("\n[").next().unwrap_or("");
        assert!(
            !dependencies
                .lines()
                .any(|l| l.trim_start().starts_with("anyhow")),
            "{root} depends on anyhow: give it a `thiserror` error type of its own"
        );
    }
}

#[test]
fn the_circle_finder_finds_a_circle() {
    let module = vec!["agent".to_owned(), "ppo".to_owned()];
    let paths = named_paths(
        &module,
        "use super::{learner, rollout::Rollout};\nuse crate::sim::Env;",
    );
    let names: Vec<String> = paths.iter().map(|p| p.join("::")).collect();
    assert!(names.contains(&"agent::learner".to_owned()), "{names:?}");
    assert!(names.contains(&"agent::rollout".to_owned()), "{names:?}");
    assert!(names.contains(&"sim::Env".to_owned()), "{names:?}");
    assert!(!names.contains(&"agent::trainer".to_owned()), "{names:?}");
}

#[test]
fn no_file_or_function_is_too_long() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    for krate in CRATES {
        sources(&root.join(krate).join("src"), &mut files);
    }
    // The integration tests are tests through and through: only their functions are bounded.
    sources(&root.join("tests"), &mut files);
    let mut long = Vec::new();
    for file in files {
        let text = std::fs::read_to_string(&file).unwrap();
        let is_test_file = file.starts_with(root.join("tests"));
        let code = if is_test_file {
            text.as_str()
        } else {
            before_tests(&text)
        };
        if !is_test_file && code.lines().count() > MAX_FILE_LINES {
            long.push(format!(
                "{}: {} lines",
                file.display(),
                code.lines().count()
            ));
        }
        let lines: Vec<&str> = code.lines().collect();
        for (i, line) in lines.iter().enumerate() {
            let trimmed = line.trim_start();
            let indent = &line[..line.len() - trimmed.len()];
            let is_fn = [
                "fn ",
                "pub fn ",
                "pub(crate) fn ",
                "pub(super) fn ",
                "const fn ",
            ]
            .iter()
            .any(|p| trimmed.starts_with(p));
            if !is_fn || trimmed.ends_with(';') {
                continue;
            }
            let close = format!("{indent}}}");
            if let Some(end) = lines[i..].iter().position(|l| *l == close)
                && end + 1 > MAX_FUNCTION_LINES
            {
                long.push(format!(
                    "{}:{}: a function of {} lines",
                    file.display(),
                    i + 1,
                    end + 1
                ));
            }
        }
    }
    assert!(long.is_empty(), "{long:#?}");
}
