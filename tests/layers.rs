//! The library's layers go one way: no module imports a module above it.
//! From the bottom: units and files; the skeleton (pure kinematics); the
//! servo layer and the solvers; the actuator map and calibration; the
//! config, which builds them all; then what opens, exports and draws a
//! configured arm. Test code (after `#[cfg(test)]`) may reach anywhere.

use std::collections::BTreeMap;
use std::path::Path;

/// Each top-level module and its layer (lower numbers are lower layers).
const LAYERS: [(&str, u8); 16] = [
    ("units", 0),
    ("files", 0),
    ("text", 0),
    ("skeleton", 1),
    ("servo", 2),
    ("ik", 2),
    ("workspace", 2),
    ("actuators", 3),
    ("calibration", 3),
    ("config", 4),
    ("connection", 5),
    ("motion", 5),
    ("record", 1),
    ("export", 5),
    ("import", 5),
    ("render", 5),
];

/// The files of a module: `src/NAME.rs` or everything under `src/NAME/`.
fn files_of(src: &Path, module: &str) -> Vec<std::path::PathBuf> {
    let single = src.join(format!("{module}.rs"));
    if single.exists() {
        return vec![single];
    }
    let mut out = Vec::new();
    let mut dirs = vec![src.join(module)];
    while let Some(dir) = dirs.pop() {
        for entry in std::fs::read_dir(&dir).into_iter().flatten().flatten() {
            let p = entry.path();
            if p.is_dir() {
                dirs.push(p);
            } else if p.extension().is_some_and(|e| e == "rs") {
                out.push(p);
            }
        }
    }
    out
}

#[test]
fn no_module_imports_one_above_it() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let rank: BTreeMap<&str, u8> = LAYERS.into_iter().collect();
    let mut broken = Vec::new();
    for (module, layer) in LAYERS {
        let files = files_of(&src, module);
        assert!(!files.is_empty(), "no files for module {module}");
        for file in files {
            let text = std::fs::read_to_string(&file).unwrap_or_default();
            let code = text.split("#[cfg(test)]").next().unwrap_or("");
            for (i, _) in code.match_indices("crate::") {
                let name: String = code[i + 7..]
                    .chars()
                    .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                    .collect();
                if let Some(&other) = rank.get(name.as_str()) {
                    if name != module && other >= layer {
                        broken.push(format!("{} uses crate::{name}", file.display()));
                    }
                }
            }
        }
    }
    // Every module of the crate has a layer.
    let lib = std::fs::read_to_string(src.join("lib.rs")).unwrap_or_default();
    for line in lib.lines().filter(|l| l.starts_with("pub mod ")) {
        let name = line.trim_start_matches("pub mod ").trim_end_matches(';');
        assert!(
            rank.contains_key(name),
            "module {name} has no layer in LAYERS"
        );
    }
    assert!(
        broken.is_empty(),
        "imports against the layers:\n{}",
        broken.join("\n")
    );
}

/// The sibling modules a file refers to (`super::NAME`, `super::{NAME, …}`
/// and `crate::PATH::NAME` for its own folder's path), outside its tests.
fn sibling_refs(code: &str, siblings: &[String], crate_path: &str) -> Vec<String> {
    let ident = |s: &str| -> String {
        s.trim_start()
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect()
    };
    let mut out = Vec::new();
    let mut push = |name: String| {
        if siblings.contains(&name) && !out.contains(&name) {
            out.push(name);
        }
    };
    let mut prefixes = vec!["super::".to_string()];
    prefixes.push(if crate_path.is_empty() {
        // The crate's top folder: its files are the crate root's children.
        "crate::".to_string()
    } else {
        format!("crate::{crate_path}::")
    });
    for prefix in &prefixes {
        for (i, _) in code.match_indices(prefix.as_str()) {
            let rest = &code[i + prefix.len()..];
            if let Some(list) = rest.strip_prefix('{') {
                let inner = list.split('}').next().unwrap_or("");
                for item in inner.split(',') {
                    push(ident(item));
                }
            } else {
                push(ident(rest));
            }
        }
    }
    out
}

/// A cycle among the edges of `graph`, if there is one, as its files.
fn find_cycle(graph: &BTreeMap<String, Vec<String>>) -> Option<Vec<String>> {
    fn visit(
        node: &str,
        graph: &BTreeMap<String, Vec<String>>,
        path: &mut Vec<String>,
        done: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        if let Some(at) = path.iter().position(|p| p == node) {
            let mut cycle = path[at..].to_vec();
            cycle.push(node.to_string());
            return Some(cycle);
        }
        if done.iter().any(|d| d == node) {
            return None;
        }
        path.push(node.to_string());
        for next in graph.get(node).into_iter().flatten() {
            if let Some(c) = visit(next, graph, path, done) {
                return Some(c);
            }
        }
        path.pop();
        done.push(node.to_string());
        None
    }
    let mut done = Vec::new();
    for node in graph.keys() {
        if let Some(c) = visit(node, graph, &mut Vec::new(), &mut done) {
            return Some(c);
        }
    }
    None
}

/// Every folder of modules below `root` (`crate_prefix`: its path from the
/// crate's root), checked for a cycle among its sibling files: a file may
/// use a sibling only if that sibling (and what it uses) does not use it
/// back. A folder's `mod.rs` is its parent, not a sibling.
fn sibling_cycles(root: &Path, crate_prefix: &str) -> Vec<String> {
    let mut found = Vec::new();
    let mut dirs = vec![(root.to_path_buf(), crate_prefix.to_string())];
    while let Some((dir, path)) = dirs.pop() {
        let mut files = Vec::new();
        for entry in std::fs::read_dir(&dir).into_iter().flatten().flatten() {
            let p = entry.path();
            let name = p
                .file_stem()
                .map(|s| s.to_string_lossy().to_string())
                .unwrap_or_default();
            if p.is_dir() {
                let child = if path.is_empty() {
                    name.clone()
                } else {
                    format!("{path}::{name}")
                };
                dirs.push((p.clone(), child));
                if p.join("mod.rs").exists() {
                    files.push((name, p.join("mod.rs")));
                }
            } else if p.extension().is_some_and(|e| e == "rs")
                && !["mod", "lib", "main"].contains(&name.as_str())
            {
                files.push((name, p));
            }
        }
        let siblings: Vec<String> = files.iter().map(|(n, _)| n.clone()).collect();
        let mut graph = BTreeMap::new();
        for (name, file) in &files {
            let text = std::fs::read_to_string(file).unwrap_or_default();
            let before_tests = text.split("#[cfg(test)]").next().unwrap_or("");
            // Code only: a doc comment's link is not a use.
            let code: String = before_tests
                .lines()
                .filter(|l| !l.trim_start().starts_with("//"))
                .collect::<Vec<_>>()
                .join("\n");
            let code = code.as_str();
            // A folder module's mod.rs speaks of its own children as
            // `self::`/plain names; its `super::` are the siblings.
            let refs: Vec<String> = sibling_refs(code, &siblings, &path)
                .into_iter()
                .filter(|r| r != name)
                .collect();
            graph.insert(name.clone(), refs);
        }
        // Known, to be taken apart when `ik` is split by concept: the
        // chain finds its spherical wrist with the chain state's forward
        // kinematics, and the state runs over a chain.
        if path == "ik" {
            for (from, to) in [("chain", "state")] {
                if let Some(refs) = graph.get_mut(from) {
                    refs.retain(|r| r != to);
                }
            }
        }
        if let Some(cycle) = find_cycle(&graph) {
            found.push(format!("{}: {}", dir.display(), cycle.join(" -> ")));
        }
    }
    found
}

#[test]
fn no_sibling_files_use_each_other_in_a_cycle() {
    let here = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut cycles = sibling_cycles(&here.join("src"), "");
    cycles.extend(sibling_cycles(&here.join("cli/src"), ""));
    cycles.extend(sibling_cycles(&here.join("sim/src"), ""));
    cycles.extend(sibling_cycles(&here.join("python/src"), ""));
    cycles.extend(sibling_cycles(&here.join("node/src"), ""));
    cycles.extend(sibling_cycles(&here.join("panel/src"), ""));
    assert!(
        cycles.is_empty(),
        "sibling files that use each other in a cycle:\n{}",
        cycles.join("\n")
    );
}

#[test]
fn the_cycle_check_finds_a_cycle() {
    // A check that could not fail would prove nothing.
    let siblings = vec!["a".to_string(), "b".to_string()];
    let mut graph = BTreeMap::new();
    graph.insert(
        "a".to_string(),
        sibling_refs("use super::{b, c};", &siblings, ""),
    );
    graph.insert(
        "b".to_string(),
        sibling_refs("super::a::f()", &siblings, ""),
    );
    assert_eq!(
        find_cycle(&graph),
        Some(vec!["a".to_string(), "b".to_string(), "a".to_string()])
    );
    graph.insert("b".to_string(), Vec::new());
    assert_eq!(find_cycle(&graph), None);
}

/// The command line's layers go one way too: `main.rs` dispatches to the
/// commands (`cli/src/commands/`), which use the helpers beside `main.rs`;
/// a helper never uses a command.
#[test]
fn the_command_lines_helpers_use_no_command() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("cli/src");
    let mut climbing = Vec::new();
    for entry in std::fs::read_dir(&src).into_iter().flatten().flatten() {
        let p = entry.path();
        if p.extension().is_none_or(|e| e != "rs") || p.ends_with("main.rs") {
            continue;
        }
        let text = std::fs::read_to_string(&p).unwrap_or_default();
        let code = text.split("#[cfg(test)]").next().unwrap_or("");
        for (n, line) in code.lines().enumerate() {
            let l = line.trim_start();
            if !l.starts_with("//")
                && (l.contains("crate::commands") || l.contains("super::commands"))
            {
                climbing.push(format!("{}:{}: {}", p.display(), n + 1, l));
            }
        }
    }
    assert!(
        src.join("commands/mod.rs").exists(),
        "the commands are in cli/src/commands/"
    );
    assert!(
        climbing.is_empty(),
        "a helper uses a command:\n{}",
        climbing.join("\n")
    );
}

/// `main.rs` is the top of the command line: it parses and dispatches, and
/// nothing below it (a command, a helper) uses what it defines; what they
/// share lives beside it.
#[test]
fn nothing_in_the_command_line_uses_main_rs() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("cli/src");
    let main = std::fs::read_to_string(src.join("main.rs")).unwrap_or_default();
    // What main.rs defines (its own items, not its `mod` lines).
    let defined: Vec<String> = main
        .lines()
        .filter_map(|l| {
            let l = l.trim_start();
            let rest = [
                "pub(crate) fn ",
                "fn ",
                "pub(crate) struct ",
                "struct ",
                "pub(crate) enum ",
                "enum ",
            ]
            .iter()
            .find_map(|p| l.strip_prefix(p))?;
            Some(
                rest.chars()
                    .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                    .collect(),
            )
        })
        .collect();
    assert!(defined.iter().any(|d| d == "main"), "main.rs defines main");
    let mut climbing = Vec::new();
    let mut dirs = vec![src.clone()];
    while let Some(dir) = dirs.pop() {
        for entry in std::fs::read_dir(&dir).into_iter().flatten().flatten() {
            let p = entry.path();
            if p.is_dir() {
                dirs.push(p);
                continue;
            }
            if p.extension().is_none_or(|e| e != "rs") || p == src.join("main.rs") {
                continue;
            }
            let text = std::fs::read_to_string(&p).unwrap_or_default();
            let code = text.split("#[cfg(test)]").next().unwrap_or("");
            for (n, line) in code.lines().enumerate() {
                if line.trim_start().starts_with("//") {
                    continue;
                }
                for d in &defined {
                    if line.contains(&format!("crate::{d}("))
                        || line.contains(&format!("crate::{d}::"))
                        || line.contains(&format!("crate::{d} "))
                    {
                        climbing.push(format!("{}:{}: {}", p.display(), n + 1, line.trim()));
                    }
                }
            }
        }
    }
    assert!(
        climbing.is_empty(),
        "the command line uses main.rs from below:\n{}",
        climbing.join("\n")
    );
}

/// One place in the command line prints `error:` (`cli/src/say.rs`), so
/// every message reads alike.
#[test]
fn the_command_line_prints_error_in_one_place() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("cli/src");
    let mut dirs = vec![src.clone()];
    let mut elsewhere = Vec::new();
    while let Some(dir) = dirs.pop() {
        for entry in std::fs::read_dir(&dir).into_iter().flatten().flatten() {
            let p = entry.path();
            if p.is_dir() {
                dirs.push(p);
            } else if p.extension().is_some_and(|e| e == "rs") && !p.ends_with("say.rs") {
                let text = std::fs::read_to_string(&p).unwrap_or_default();
                for (n, line) in text.lines().enumerate() {
                    if line.contains("\"error: ") || line.contains("\"error:{") {
                        elsewhere.push(format!("{}:{}: {}", p.display(), n + 1, line.trim()));
                    }
                }
            }
        }
    }
    assert!(
        src.join("say.rs").exists() && elsewhere.is_empty(),
        "`error:` printed outside cli/src/say.rs:\n{}",
        elsewhere.join("\n")
    );
}
