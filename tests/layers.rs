//! The module graph of `src/` has no circle and no arrow up (`docs/architecture.md`): every
//! `crate::` path (`taco::` in the binary's `cli/`) names a module of the same or a lower
//! layer, and no stage names another stage. Run `cargo test --test layers -- --nocapture`
//! to print the graph and the lines of every module.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The layers, lowest first. A module may use modules of lower layers, and of its own
/// layer where that layer allows it; the graph must be acyclic either way.
const LAYERS: [(&str, &[&str], bool); 6] = [
    ("base", &["mesh", "io", "synth", "ffi", "progress"], true),
    (
        "engines",
        &[
            "remesh",
            "nn",
            "maps",
            "pairs",
            "spectral",
            "ldlt",
            "geodesics",
            "pointcloud",
            "lowres",
            "distance",
            "surface",
            "vts",
            "dataset",
            "render",
            "track",
        ],
        true,
    ),
    (
        "infrastructure",
        &["manifest", "versions", "store", "shard", "runner"],
        true,
    ),
    // Stages never use one another.
    ("stages", &["build", "eval", "matching", "bench"], false),
    ("report", &["report"], false),
    ("front ends", &["cli", "capi"], false),
];

fn layer_of(module: &str) -> Option<usize> {
    LAYERS.iter().position(|(_, ms, _)| ms.contains(&module))
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The top-level module a file of `src/` belongs to (`lib.rs`: `versions`, the only
/// items it defines besides re-exports; `main.rs`: `cli`).
fn module_of(rel: &Path) -> String {
    let first = rel
        .components()
        .next()
        .unwrap()
        .as_os_str()
        .to_string_lossy();
    match first.as_ref() {
        "lib.rs" => "versions".to_string(),
        "main.rs" => "cli".to_string(),
        f => f.trim_end_matches(".rs").to_string(),
    }
}

/// The code of a file without comments and without its `#[cfg(test)]` tail.
fn code(text: &str) -> String {
    let text = text.split("#[cfg(test)]").next().unwrap();
    text.lines()
        .map(|l| l.split("//").next().unwrap())
        .collect::<Vec<_>>()
        .join("\n")
}

/// The top-level modules named after `root::` (`crate` or `taco`), braces expanded.
fn named_modules(code: &str, root: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let prefix = format!("{root}::");
    let mut rest = code;
    while let Some(i) = rest.find(&prefix) {
        let before = rest[..i].chars().last();
        rest = &rest[i + prefix.len()..];
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
            continue;
        }
        if let Some(group) = rest.strip_prefix('{') {
            // `use crate::{a::b, c, d::{e, f}}`: the first segment of every top-level item.
            let mut depth = 0;
            let mut item = String::new();
            let mut at_start = true;
            for ch in group.chars() {
                match ch {
                    '{' => depth += 1,
                    '}' if depth == 0 => break,
                    '}' => depth -= 1,
                    ',' if depth == 0 => {
                        at_start = true;
                        continue;
                    }
                    _ => {}
                }
                if depth == 0 && at_start {
                    if ch.is_alphanumeric() || ch == '_' {
                        item.push(ch);
                    } else if !item.is_empty() {
                        out.insert(std::mem::take(&mut item));
                        at_start = false;
                    }
                }
            }
            if !item.is_empty() {
                out.insert(item);
            }
        } else {
            let name: String = rest
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            if !name.is_empty() {
                out.insert(name);
            }
        }
    }
    out
}

/// Root items re-exported or defined by `lib.rs`, mapped to their modules.
fn resolve(name: &str) -> String {
    match name {
        "Mesh" => "mesh".to_string(),
        "Versions" => "versions".to_string(),
        n => n.to_string(),
    }
}

#[test]
fn the_module_graph_has_no_circle_and_no_arrow_up() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut edges: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let mut lines: BTreeMap<String, usize> = BTreeMap::new();
    for f in &files {
        let rel = f.strip_prefix(&src).unwrap();
        let module = module_of(rel);
        let text = std::fs::read_to_string(f).unwrap();
        *lines.entry(module.clone()).or_default() += text.lines().count();
        let root = if module == "cli" { "taco" } else { "crate" };
        let code = code(&text);
        let mut names = named_modules(&code, root);
        if rel == Path::new("lib.rs") {
            // The crate root names its modules without `crate::` (`pub mod` and `pub use`
            // lines aside).
            let body: String = code
                .lines()
                .filter(|l| !l.starts_with("pub mod") && !l.starts_with("pub use"))
                .collect::<Vec<_>>()
                .join("\n");
            names.extend(
                LAYERS
                    .iter()
                    .flat_map(|(_, ms, _)| ms.iter())
                    .filter(|m| !named_modules(&body, m).is_empty())
                    .map(|m| m.to_string()),
            );
        }
        for n in names {
            let target = resolve(&n);
            if target != module {
                edges.entry(module.clone()).or_default().insert(target);
            }
        }
    }
    let mut problems = Vec::new();
    for m in lines.keys() {
        if layer_of(m).is_none() {
            problems.push(format!("{m}: in no layer (add it to LAYERS)"));
        }
    }
    for (from, tos) in &edges {
        for to in tos {
            let (Some(lf), Some(lt)) = (layer_of(from), layer_of(to)) else {
                if layer_of(to).is_none() && !lines.contains_key(to) {
                    problems.push(format!("{from} -> {to}: not a module of src/"));
                }
                continue;
            };
            if lt > lf {
                problems.push(format!(
                    "{from} ({}) -> {to} ({}): an arrow up",
                    LAYERS[lf].0, LAYERS[lt].0
                ));
            } else if lt == lf && !LAYERS[lf].2 {
                problems.push(format!(
                    "{from} -> {to}: two {} use each other",
                    LAYERS[lf].0
                ));
            }
        }
    }
    // Circles: a depth-first search for a back edge.
    fn visit<'a>(
        m: &'a str,
        edges: &'a BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<&'a str, u8>,
        path: &mut Vec<&'a str>,
        problems: &mut Vec<String>,
    ) {
        state.insert(m, 1);
        path.push(m);
        for t in edges.get(m).into_iter().flatten() {
            match state.get(t.as_str()) {
                Some(1) => {
                    let at = path.iter().position(|p| p == t).unwrap();
                    problems.push(format!("circle: {} -> {t}", path[at..].join(" -> ")));
                }
                Some(_) => {}
                None => visit(t, edges, state, path, problems),
            }
        }
        path.pop();
        state.insert(m, 2);
    }
    let mut state = BTreeMap::new();
    for m in lines.keys() {
        if !state.contains_key(m.as_str()) {
            visit(m, &edges, &mut state, &mut Vec::new(), &mut problems);
        }
    }
    for (i, (name, modules, _)) in LAYERS.iter().enumerate() {
        println!("{i} {name}:");
        for m in modules.iter() {
            let uses: Vec<&str> = edges
                .get(*m)
                .into_iter()
                .flatten()
                .map(String::as_str)
                .collect();
            println!(
                "  {m:<10} {:>5} lines -> {}",
                lines.get(*m).copied().unwrap_or(0),
                uses.join(" ")
            );
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn the_parser_reads_groups_and_paths() {
    let code = "use crate::{io::read_mesh, store::{cache::Cache, verify}, Mesh};\n\
                let x = crate::geodesics::BLOCK; let y = notcrate::a;";
    let names: Vec<String> = named_modules(code, "crate").into_iter().collect();
    assert_eq!(names, ["Mesh", "geodesics", "io", "store"]);
}
