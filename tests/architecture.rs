//! The shape of `src/` holds: no file over 600 lines, no import circle between modules (a
//! module may use its ancestors, as Rust's re-exports do, but two modules that are not one
//! inside the other never use each other, directly or around a longer loop), no module using
//! a higher stage of the pipeline (re-exports followed to where an item lives), and no clippy
//! allow without a reason (in examples, benches and tests too).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn sources() -> Vec<(PathBuf, String)> {
    let out = rust_files("src");
    assert!(out.len() > 40, "found only {} source files", out.len());
    out
}

/// Every `.rs` file under `dir` (relative to the crate), with its text.
fn rust_files(dir: &str) -> Vec<(PathBuf, String)> {
    fn walk(dir: &Path, out: &mut Vec<(PathBuf, String)>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(&path, out);
            } else if path.extension().is_some_and(|e| e == "rs") {
                let text = std::fs::read_to_string(&path).unwrap();
                out.push((path, text));
            }
        }
    }
    let mut out = Vec::new();
    walk(&Path::new(env!("CARGO_MANIFEST_DIR")).join(dir), &mut out);
    out.sort();
    out
}

/// `src/graph/build/mod.rs` → `["graph", "build"]`; `src/lib.rs` → `[]`.
fn module_of(path: &Path) -> Vec<String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let rel = path.strip_prefix(&root).unwrap().with_extension("");
    let mut parts: Vec<String> = rel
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

/// The code of a file without its comments and without its `#[cfg(test)] mod tests`.
fn code(text: &str) -> String {
    let body = text.split("#[cfg(test)]\nmod tests").next().unwrap();
    body.lines()
        .filter(|l| !l.trim_start().starts_with("//"))
        .collect::<Vec<_>>()
        .join("\n")
}

/// Every `crate::…`, `super::…` or `self::…` path in `code`, as segments.
fn paths(code: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let bytes = code.as_bytes();
    for start in ["crate::", "super::", "self::"] {
        let mut from = 0;
        while let Some(i) = code[from..].find(start) {
            let at = from + i;
            from = at + start.len();
            if at > 0 && (bytes[at - 1].is_ascii_alphanumeric() || bytes[at - 1] == b'_') {
                continue;
            }
            let end = code[at..]
                .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == ':'))
                .map_or(code.len(), |e| at + e);
            let segments: Vec<String> = code[at..end]
                .split("::")
                .filter(|s| !s.is_empty())
                .map(str::to_string)
                .collect();
            out.push(segments);
        }
    }
    out
}

#[test]
fn no_source_file_is_over_600_lines() {
    let long: Vec<String> = sources()
        .iter()
        .filter(|(_, text)| text.lines().count() > 600)
        .map(|(p, text)| format!("{} ({} lines)", p.display(), text.lines().count()))
        .collect();
    assert!(long.is_empty(), "over 600 lines: {long:?}");
}

/// `segments` (a `crate::`, `self::` or `super::` path, or one relative to `here`) as a path
/// from the crate root.
fn absolute(here: &[String], segments: &[String]) -> Vec<String> {
    let mut full = here.to_vec();
    let mut rest = segments;
    match rest.first().map(String::as_str) {
        Some("crate") => {
            full.clear();
            rest = &rest[1..];
        }
        Some("self") => rest = &rest[1..],
        _ => {
            while rest.first().is_some_and(|s| s == "super") {
                full.pop();
                rest = &rest[1..];
            }
        }
    }
    full.extend(rest.iter().cloned());
    full
}

/// The modules of `src/` (each file's, and the inline `pub mod name { … }` blocks such as the
/// prelude), and every name a module re-exports (`pub use a::b::{C, D as E};`) with the path
/// it names, from the crate root.
struct ModuleMap {
    modules: BTreeSet<Vec<String>>,
    reexports: BTreeMap<(Vec<String>, String), Vec<String>>,
}

impl ModuleMap {
    fn of(files: &[(PathBuf, String)]) -> Self {
        let mut modules = BTreeSet::new();
        let mut reexports = BTreeMap::new();
        for (path, text) in files {
            let file_module = module_of(path);
            modules.insert(file_module.clone());
            let code = code(text);
            // Inline modules: the text between `pub mod name {` and its closing brace.
            let mut blocks = vec![(file_module.clone(), code.clone())];
            let mut from = 0;
            while let Some(i) = code[from..].find("pub mod ") {
                let at = from + i + "pub mod ".len();
                from = at;
                let name: String = code[at..]
                    .chars()
                    .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                    .collect();
                let after = &code[at + name.len()..];
                if !after.trim_start().starts_with('{') {
                    continue;
                }
                let open = at + name.len() + after.find('{').unwrap();
                let mut depth = 0;
                let close = code[open..]
                    .char_indices()
                    .find(|&(_, c)| {
                        depth += match c {
                            '{' => 1,
                            '}' => -1,
                            _ => 0,
                        };
                        depth == 0
                    })
                    .map_or(code.len(), |(k, _)| open + k);
                let mut inner = file_module.clone();
                inner.push(name);
                modules.insert(inner.clone());
                blocks.push((inner, code[open + 1..close].to_string()));
                // The outer block keeps its own statements only.
                blocks[0].1 = blocks[0].1.replace(&code[open + 1..close], "");
            }
            for (module, text) in blocks {
                for statement in text.split(';') {
                    let statement = statement.trim();
                    let Some(body) = statement
                        .strip_prefix("pub use ")
                        .or_else(|| statement.strip_prefix("pub(crate) use "))
                    else {
                        continue;
                    };
                    let body: String = body.split_whitespace().collect::<Vec<_>>().join(" ");
                    let (prefix, names) = match body.split_once('{') {
                        Some((prefix, names)) => {
                            (prefix.trim_end_matches("::"), names.trim_end_matches('}'))
                        }
                        None => match body.rsplit_once("::") {
                            Some((prefix, name)) => (prefix, name),
                            None => continue,
                        },
                    };
                    let prefix: Vec<String> = prefix.split("::").map(str::to_string).collect();
                    for name in names.split(',').map(str::trim).filter(|n| !n.is_empty()) {
                        let (name, alias) = name.split_once(" as ").unwrap_or((name, name));
                        let mut source = prefix.clone();
                        source.push(name.trim().to_string());
                        reexports.insert(
                            (module.clone(), alias.trim().to_string()),
                            absolute(&module, &source),
                        );
                    }
                }
            }
        }
        ModuleMap { modules, reexports }
    }

    /// The module a path from the crate root uses: the longest prefix that is a module, after
    /// following re-exports to where the item lives (a `crate::prelude::X` or a
    /// `crate::synthesis::Foot` names the module that defines it).
    fn target(&self, mut full: Vec<String>) -> Option<Vec<String>> {
        for _ in 0..8 {
            let module = (0..=full.len())
                .rev()
                .map(|k| full[..k].to_vec())
                .find(|m| self.modules.contains(m))?;
            let Some(next) = full.get(module.len()) else {
                return Some(module);
            };
            match self.reexports.get(&(module.clone(), next.clone())) {
                Some(source) => {
                    let mut followed = source.clone();
                    followed.extend(full[module.len() + 1..].iter().cloned());
                    full = followed;
                }
                None => return Some(module),
            }
        }
        None
    }
}

/// For each module, the modules outside its own line (neither inside it nor around it) that
/// its code's paths reach, re-exports followed.
fn module_uses() -> BTreeMap<Vec<String>, BTreeSet<Vec<String>>> {
    let files = sources();
    let map = ModuleMap::of(&files);
    let mut uses: BTreeMap<Vec<String>, BTreeSet<Vec<String>>> = BTreeMap::new();
    for (path, text) in &files {
        let here = module_of(path);
        for segments in paths(&code(text)) {
            let Some(target) = map.target(absolute(&here, &segments)) else {
                continue;
            };
            let related = target.starts_with(&here) || here.starts_with(&target);
            if !related {
                uses.entry(here.clone()).or_default().insert(target);
            }
        }
    }
    uses
}

/// The stages of docs/architecture.md, lowest first: a module may use its own stage and
/// those before it, never one after.
const STAGES: [&str; 14] = [
    "skeleton",
    "clip",
    "stats",
    "ground",
    "surface",
    "formats",
    "sample",
    "database",
    "motion",
    "graph",
    "synthesis",
    "retarget",
    "mannequin",
    "plugin",
];

#[test]
fn no_module_imports_a_higher_stage() {
    let stage = |m: &[String]| {
        m.first()
            .and_then(|top| STAGES.iter().position(|s| s == top))
    };
    let mut upward = Vec::new();
    for (here, targets) in module_uses() {
        let Some(own) = stage(&here) else {
            continue;
        };
        for target in targets {
            if stage(&target).is_some_and(|t| t > own) {
                upward.push(format!("{} uses {}", here.join("::"), target.join("::")));
            }
        }
    }
    assert!(upward.is_empty(), "upward imports: {upward:?}");
    // Every top-level module has a stage, so none escapes the check.
    let tops: BTreeSet<String> = sources()
        .iter()
        .filter_map(|(p, _)| module_of(p).first().cloned())
        .filter(|t| t != "bin")
        .collect();
    let unstaged: Vec<&String> = tops
        .iter()
        .filter(|t| !STAGES.contains(&t.as_str()))
        .collect();
    assert!(unstaged.is_empty(), "modules without a stage: {unstaged:?}");
}

/// The re-exports are seen through: `crate::prelude::MotionGraphPlugin` is a use of `plugin`,
/// `crate::Clip` a use of `clip`.
#[test]
fn a_reexport_leads_to_the_module_that_defines_it() {
    let map = ModuleMap::of(&sources());
    let path = |p: &str| p.split("::").map(str::to_string).collect::<Vec<_>>();
    assert_eq!(
        map.target(path("prelude::MotionGraphPlugin")),
        Some(path("plugin"))
    );
    assert_eq!(map.target(path("Clip")), Some(path("clip")));
    assert_eq!(
        map.target(path("graph::build_graph")),
        Some(path("graph::build"))
    );
}

#[test]
fn no_import_circle_between_modules() {
    let uses = module_uses();
    // A module that can reach itself through `uses` is on a circle.
    let mut circles = Vec::new();
    for start in uses.keys() {
        let mut seen = BTreeSet::new();
        let mut stack: Vec<&Vec<String>> = uses[start].iter().collect();
        while let Some(m) = stack.pop() {
            if m == start {
                circles.push(start.join("::"));
                break;
            }
            if seen.insert(m.clone()) {
                stack.extend(uses.get(m).into_iter().flatten());
            }
        }
    }
    assert!(
        uses.len() > 20,
        "only {} modules use others: the scan is broken",
        uses.len()
    );
    assert!(
        circles.is_empty(),
        "modules on an import circle: {circles:?}"
    );
}

#[test]
fn every_clippy_allow_gives_a_reason() {
    let mut bare = Vec::new();
    let files = ["src", "examples", "benches", "tests"]
        .iter()
        .flat_map(|d| rust_files(d));
    for (path, text) in files {
        let lines: Vec<&str> = text.lines().collect();
        for (i, line) in lines.iter().enumerate() {
            if !(line.contains("#[allow(") || line.contains("#![allow(")) {
                continue;
            }
            // The attribute, up to its closing `]`.
            let attribute: String = lines[i..]
                .iter()
                .take(6)
                .copied()
                .collect::<Vec<_>>()
                .join(" ");
            let attribute = &attribute[..attribute.find(']').unwrap_or(attribute.len())];
            if attribute.contains("clippy::") && !attribute.contains("reason =") {
                bare.push(format!("{}:{}", path.display(), i + 1));
            }
        }
    }
    assert!(bare.is_empty(), "clippy allows without a reason: {bare:?}");
}
