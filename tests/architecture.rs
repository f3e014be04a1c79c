//! The module boundaries of `docs/architecture.md`, checked on the source: which top-level
//! modules each one may import (the pipeline `camera → pano → depth → mesh → render → export`
//! with `io` and `rng` below everything, `eval`, `synth` and `train` beside), so that no import
//! cycle can appear; and that the command line (`src/cli/`) is the binary's alone, its
//! dependencies unused by the library.
//!
//! Imports are `crate::MODULE` paths (also inside `use crate::{…}` groups) in code outside
//! comments and outside `#[cfg(test)]` modules (tests may use any module).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The pipeline, in order: a module may import the ones before it.
const PIPELINE: &[&str] = &["camera", "pano", "depth", "mesh", "render", "export"];
/// Leaves any module may import.
const LEAVES: &[&str] = &["io", "rng"];

/// What top-level module `m` may import (`docs/architecture.md`, "Import rules"); `None` for
/// a module the rules do not know.
fn allowed(m: &str) -> Option<Vec<&'static str>> {
    let mut ok: Vec<&str> = Vec::new();
    if let Some(i) = PIPELINE.iter().position(|p| *p == m) {
        ok.extend(&PIPELINE[..i]);
    } else {
        match m {
            "io" | "rng" => return Some(Vec::new()),
            "dataset" => ok.push("camera"),
            // On top of the pipeline: the crate's error wraps every stage's, and the
            // converter runs the stages.
            "error" => ok.extend(PIPELINE),
            "pipeline" => ok.extend(PIPELINE.iter().chain(&["error"])),
            // Beside the command line: running many photos, serving the viewer.
            "batch" | "video" | "view" => ok.extend(PIPELINE.iter().chain(&["error", "pipeline"])),
            "eval" => ok.extend(PIPELINE),
            "synth" => ok.extend(PIPELINE.iter().chain(&["dataset"])),
            "train" => ok.extend(PIPELINE.iter().chain(&["dataset", "eval"])),
            _ => return None,
        }
    }
    ok.extend(LEAVES);
    Some(ok)
}

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// The command line's own dependencies (Cargo feature `cli`), which the library must not use.
const CLI_DEPENDENCIES: &[&str] = &["anyhow", "clap", "indicatif", "ctrlc"];

/// Top-level modules of the library: folders and files of `src/` other than the crate roots and
/// the binary's `cli`.
fn modules() -> BTreeSet<String> {
    std::fs::read_dir(src())
        .unwrap()
        .filter_map(|e| {
            let e = e.unwrap();
            let name = e.file_name().into_string().unwrap();
            if e.path().is_dir() {
                (name != "cli").then_some(name)
            } else {
                name.strip_suffix(".rs").filter(|n| *n != "lib" && *n != "main").map(str::to_owned)
            }
        })
        .collect()
}

/// The `.rs` files of module `m`, test-only files (`tests.rs`, `tests/`) left out.
fn files_of(m: &str) -> Vec<PathBuf> {
    let dir = src().join(m);
    if !dir.is_dir() {
        return vec![src().join(format!("{m}.rs"))];
    }
    let mut out = Vec::new();
    let mut stack = vec![dir];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            if p.is_dir() {
                if name != "tests" {
                    stack.push(p);
                }
            } else if name.ends_with(".rs") && name != "tests.rs" {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// The code of a file: line comments removed, cut at its first `#[cfg(test)]` module.
fn code(text: &str) -> String {
    let mut out = String::new();
    let mut lines = text.lines().peekable();
    while let Some(line) = lines.next() {
        let t = line.trim_start();
        if t.starts_with("#[cfg(test)]") && lines.peek().is_some_and(|n| n.trim_start().starts_with("mod ")) {
            break;
        }
        out.push_str(line.split("//").next().unwrap());
        out.push('\n');
    }
    out
}

/// The top-level modules a piece of code names through `crate::`.
fn imports(code: &str) -> BTreeSet<String> {
    let mut found = BTreeSet::new();
    let ident = |s: &str| s.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect::<String>();
    for (i, _) in code.match_indices("crate::") {
        let rest = &code[i + "crate::".len()..];
        if let Some(group) = rest.strip_prefix('{') {
            // `use crate::{a::b, c, d::{e, f}}`: the first segment of each path at depth 1.
            let mut depth = 1;
            let mut start = true;
            for (j, c) in group.char_indices() {
                match c {
                    '{' => depth += 1,
                    '}' => {
                        depth -= 1;
                        if depth == 0 {
                            break;
                        }
                    }
                    ',' if depth == 1 => start = true,
                    c if start && depth == 1 && !c.is_whitespace() => {
                        found.insert(ident(&group[j..]));
                        start = false;
                    }
                    _ => {}
                }
            }
        } else {
            found.insert(ident(rest));
        }
    }
    found
}

/// Module → the other top-level modules it imports, with one file that does.
fn graph() -> Graph {
    let mods = modules();
    let mut g = BTreeMap::new();
    for m in &mods {
        let mut deps = BTreeMap::new();
        for f in files_of(m) {
            let text = std::fs::read_to_string(&f).unwrap();
            for d in imports(&code(&text)) {
                if &d != m && mods.contains(&d) {
                    deps.entry(d).or_insert_with(|| f.clone());
                }
            }
        }
        g.insert(m.clone(), deps);
    }
    g
}

/// The crates of `candidates` a piece of code names by path (`name::…`, in `use` lines too).
fn crates_named<'a>(code: &str, candidates: &[&'a str]) -> BTreeSet<&'a str> {
    let word = |c: char| c.is_alphanumeric() || c == '_';
    candidates
        .iter()
        .copied()
        .filter(|name| code.match_indices(&format!("{name}::")).any(|(i, _)| !code[..i].ends_with(word)))
        .collect()
}

#[test]
fn the_command_line_is_the_binarys_and_its_dependencies_are_not_the_librarys() {
    let lib = std::fs::read_to_string(src().join("lib.rs")).unwrap();
    assert!(!code(&lib).contains("mod cli"), "src/lib.rs declares the command line; it belongs to src/main.rs");
    let main = std::fs::read_to_string(src().join("main.rs")).unwrap();
    assert!(code(&main).lines().any(|l| l.trim() == "mod cli;"), "src/main.rs no longer declares `mod cli;`");
    let mut wrong = Vec::new();
    for m in modules() {
        for f in files_of(&m) {
            let text = std::fs::read_to_string(&f).unwrap();
            for name in crates_named(&code(&text), CLI_DEPENDENCIES) {
                wrong.push(format!("{} uses {name}, a dependency of the command line only", f.display()));
            }
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

#[test]
fn modules_import_only_what_the_architecture_allows() {
    let mut wrong = Vec::new();
    for (m, deps) in graph() {
        let Some(ok) = allowed(&m) else {
            wrong.push(format!("module {m} is in no rule of docs/architecture.md (nor of `allowed` here)"));
            continue;
        };
        for (d, file) in deps {
            if !ok.contains(&d.as_str()) {
                wrong.push(format!("{m} may not import {d}: {}", file.display()));
            }
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

type Graph = BTreeMap<String, BTreeMap<String, PathBuf>>;

/// A cycle of `g` (its modules in order, the first repeated at the end), if there is one.
fn find_cycle(g: &Graph) -> Option<Vec<String>> {
    fn visit<'a>(
        g: &'a Graph,
        m: &'a str,
        path: &mut Vec<&'a str>,
        done: &mut BTreeSet<&'a str>,
    ) -> Option<Vec<String>> {
        if let Some(i) = path.iter().position(|p| *p == m) {
            let mut cycle: Vec<String> = path[i..].iter().map(|s| s.to_string()).collect();
            cycle.push(m.to_owned());
            return Some(cycle);
        }
        if !done.insert(m) {
            return None;
        }
        path.push(m);
        for d in g.get(m).into_iter().flat_map(|d| d.keys()) {
            if let Some(c) = visit(g, d, path, done) {
                return Some(c);
            }
        }
        path.pop();
        None
    }
    let mut done = BTreeSet::new();
    g.keys().find_map(|m| visit(g, m, &mut Vec::new(), &mut done))
}

#[test]
fn top_level_modules_have_no_import_cycle() {
    if let Some(cycle) = find_cycle(&graph()) {
        panic!("import cycle: {}", cycle.join(" → "));
    }
}

#[test]
fn the_checker_sees_groups_paths_and_cycles_and_skips_comments_and_tests() {
    let text = "use crate::{camera::Cylinder, io, pano::{A, B}};\n// crate::cli in a comment\nfn f() { crate::rng::Rng::new(1); }\n#[cfg(test)]\nmod tests {\n    use crate::train;\n}\n";
    let found: Vec<String> = imports(&code(text)).into_iter().collect();
    assert_eq!(found, ["camera", "io", "pano", "rng"]);
    let graph = |edges: &[(&str, &str)]| -> Graph {
        let mut g = Graph::new();
        for (m, d) in edges {
            g.entry(m.to_string()).or_default().insert(d.to_string(), PathBuf::new());
        }
        g
    };
    assert_eq!(find_cycle(&graph(&[("a", "b"), ("b", "c"), ("c", "a")])).unwrap(), ["a", "b", "c", "a"]);
    assert_eq!(find_cycle(&graph(&[("a", "b"), ("b", "c"), ("a", "c")])), None);
    let named = crates_named("use clap::Args;\nfn f() -> anyhow::Result<()> { my_clap::x(); }\n", CLI_DEPENDENCIES);
    assert_eq!(named.into_iter().collect::<Vec<_>>(), ["anyhow", "clap"]);
}
