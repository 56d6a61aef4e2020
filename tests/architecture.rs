//! ARCHITECTURE.md stays true to the code: its crate graph is exactly the workspace's
//! `[dependencies]` between mfprc crates; the crates it calls free of the network stack
//! (no tokio, tonic, hyper, axum or rusqlite in their dependency closure, read from
//! Cargo.lock) stay free of it; no two files of a crate import each other in a circle; and a
//! source file over 800 lines says at its top why.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Every workspace crate: its folder name under `crates/` and its manifest.
fn crates() -> BTreeMap<String, toml::Table> {
    let mut out = BTreeMap::new();
    for entry in std::fs::read_dir(root().join("crates")).unwrap() {
        let dir = entry.unwrap().path();
        let manifest = dir.join("Cargo.toml");
        if manifest.is_file() {
            let name = dir.file_name().unwrap().to_string_lossy().to_string();
            out.insert(name, read(&manifest).parse::<toml::Table>().unwrap());
        }
    }
    out
}

fn package_name(manifest: &toml::Table) -> String {
    manifest["package"]["name"].as_str().unwrap().to_string()
}

/// The names in a manifest's `[dependencies]` (not dev- or build-dependencies).
fn normal_dependencies(manifest: &toml::Table) -> Vec<String> {
    manifest
        .get("dependencies")
        .and_then(|d| d.as_table())
        .map(|t| t.keys().cloned().collect())
        .unwrap_or_default()
}

/// The graph between workspace crates by folder name, from the manifests.
fn manifest_graph() -> BTreeMap<String, BTreeSet<String>> {
    let crates = crates();
    let by_package: BTreeMap<String, String> = crates
        .iter()
        .map(|(dir, m)| (package_name(m), dir.clone()))
        .collect();
    crates
        .iter()
        .map(|(dir, m)| {
            let deps = normal_dependencies(m)
                .into_iter()
                .filter_map(|d| by_package.get(&d).cloned())
                .collect();
            (dir.clone(), deps)
        })
        .collect()
}

/// The ```text block under ARCHITECTURE.md's "## Crate graph": `crate -> a, b` per line
/// (`-` for none), and the line `free of the network stack: a, b, ...`.
fn documented() -> (BTreeMap<String, BTreeSet<String>>, BTreeSet<String>) {
    let doc = read(&root().join("ARCHITECTURE.md"));
    let section = doc
        .split("\n## Crate graph")
        .nth(1)
        .expect("ARCHITECTURE.md has a `## Crate graph` section");
    let block = section
        .split("```text\n")
        .nth(1)
        .and_then(|b| b.split("```").next())
        .expect("the crate graph is a ```text block");
    let mut graph = BTreeMap::new();
    let mut free = BTreeSet::new();
    for line in block.lines().map(str::trim).filter(|l| !l.is_empty()) {
        if let Some(list) = line.strip_prefix("free of the network stack:") {
            free = list.split(',').map(|s| s.trim().to_string()).collect();
        } else if let Some((from, to)) = line.split_once("->") {
            let deps = to
                .split(',')
                .map(str::trim)
                .filter(|d| *d != "-" && !d.is_empty())
                .map(String::from)
                .collect();
            graph.insert(from.trim().to_string(), deps);
        } else {
            panic!("ARCHITECTURE.md's crate graph: cannot read the line `{line}`");
        }
    }
    (graph, free)
}

#[test]
fn architecture_crate_graph_is_the_manifests_graph() {
    let (doc, _) = documented();
    let actual = manifest_graph();
    let mut problems = Vec::new();
    for (krate, deps) in &actual {
        let Some(shown) = doc.get(krate) else {
            problems.push(format!("crate {krate} is not in the graph"));
            continue;
        };
        for d in deps.difference(shown) {
            problems.push(format!(
                "{krate} depends on {d}, which the graph does not show"
            ));
        }
        for d in shown.difference(deps) {
            problems.push(format!(
                "the graph shows {krate} -> {d}, which Cargo.toml does not have"
            ));
        }
    }
    for krate in doc.keys().filter(|k| !actual.contains_key(*k)) {
        problems.push(format!(
            "the graph names {krate}, which is not a workspace crate"
        ));
    }
    assert!(
        problems.is_empty(),
        "ARCHITECTURE.md:\n{}",
        problems.join("\n")
    );
}

/// Packages by name in Cargo.lock, each with its dependencies' names.
fn lock_graph() -> BTreeMap<String, BTreeSet<String>> {
    let lock: toml::Table = read(&root().join("Cargo.lock")).parse().unwrap();
    let mut out: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for package in lock["package"].as_array().unwrap() {
        let name = package["name"].as_str().unwrap().to_string();
        let deps = package
            .get("dependencies")
            .and_then(|d| d.as_array())
            .map(|a| {
                a.iter()
                    .map(|d| d.as_str().unwrap().split(' ').next().unwrap().to_string())
                    .collect::<Vec<_>>()
            })
            .unwrap_or_default();
        out.entry(name).or_default().extend(deps);
    }
    out
}

#[test]
fn domain_crates_stay_free_of_the_network_stack() {
    const NETWORK: [&str; 5] = ["tokio", "tonic", "hyper", "axum", "rusqlite"];
    let (_, free) = documented();
    assert!(
        free.len() >= 6,
        "ARCHITECTURE.md names the crates free of the network stack"
    );
    let crates = crates();
    let lock = lock_graph();
    for krate in &free {
        let manifest = crates
            .get(krate)
            .unwrap_or_else(|| panic!("{krate} is not a workspace crate"));
        // Workspace crates contribute their normal dependencies only (Cargo.lock lists their
        // dev-dependencies too); everything else is followed through Cargo.lock.
        let mut seen = BTreeSet::new();
        let mut todo: Vec<(String, String)> = normal_dependencies(manifest)
            .into_iter()
            .map(|d| (d, package_name(manifest)))
            .collect();
        while let Some((name, from)) = todo.pop() {
            assert!(
                !NETWORK.contains(&name.as_str()),
                "{krate} reaches {name} (through {from}); it must stay free of the network stack"
            );
            if !seen.insert(name.clone()) {
                continue;
            }
            let next: Vec<String> = match crates.values().find(|m| package_name(m) == name) {
                Some(m) => normal_dependencies(m),
                None => lock.get(&name).into_iter().flatten().cloned().collect(),
            };
            todo.extend(next.into_iter().map(|n| (n, name.clone())));
        }
    }
}

// ---------------------------------------------------------------------------------------
// Imports between the files of a crate
// ---------------------------------------------------------------------------------------

/// `text` without comments, string and char literals (lifetimes kept).
fn strip_literals(text: &str) -> String {
    let c: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < c.len() {
        let next = c.get(i + 1).copied();
        if c[i] == '/' && next == Some('/') {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if c[i] == '/' && next == Some('*') {
            let mut depth = 0;
            while i < c.len() {
                if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                    depth += 1;
                    i += 2;
                } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
            out.push(' ');
        } else if c[i] == 'r'
            && (next == Some('"') || next == Some('#'))
            && (i == 0 || !(c[i - 1].is_alphanumeric() || c[i - 1] == '_'))
        {
            let mut j = i + 1;
            let mut hashes = 0;
            while c.get(j) == Some(&'#') {
                hashes += 1;
                j += 1;
            }
            if c.get(j) != Some(&'"') {
                out.push(c[i]);
                i += 1;
                continue;
            }
            j += 1;
            loop {
                if j >= c.len() {
                    break;
                }
                if c[j] == '"' && (0..hashes).all(|k| c.get(j + 1 + k) == Some(&'#')) {
                    j += 1 + hashes;
                    break;
                }
                j += 1;
            }
            out.push_str("\"\"");
            i = j;
        } else if c[i] == '"' {
            i += 1;
            while i < c.len() && c[i] != '"' {
                if c[i] == '\\' {
                    i += 1;
                }
                i += 1;
            }
            i += 1;
            out.push_str("\"\"");
        } else if c[i] == '\'' {
            // A char literal is 'x' or '\..'; anything else is a lifetime.
            if next == Some('\\') {
                i += 2;
                while i < c.len() && c[i] != '\'' {
                    i += 1;
                }
                i += 1;
                out.push_str("' '");
            } else if c.get(i + 2) == Some(&'\'') {
                i += 3;
                out.push_str("' '");
            } else {
                out.push(c[i]);
                i += 1;
            }
        } else {
            out.push(c[i]);
            i += 1;
        }
    }
    out
}

fn is_ident(ch: char) -> bool {
    ch.is_alphanumeric() || ch == '_'
}

/// `text` without `#[cfg(test)] mod name { ... }` blocks (their `super` is the file itself).
fn strip_test_modules(text: &str) -> String {
    let mut out = text.to_string();
    while let Some(at) = out.find("#[cfg(test)]") {
        let rest = &out[at + "#[cfg(test)]".len()..];
        let trimmed = rest.trim_start();
        let inline = trimmed.starts_with("mod ")
            && trimmed
                .find('{')
                .is_some_and(|b| trimmed.find(';').is_none_or(|s| b < s));
        if !inline {
            out.replace_range(at..at + "#[cfg(test)]".len(), "");
            continue;
        }
        let open =
            at + "#[cfg(test)]".len() + (rest.len() - trimmed.len()) + trimmed.find('{').unwrap();
        let mut depth = 0;
        let mut end = out.len();
        for (k, ch) in out[open..].char_indices() {
            match ch {
                '{' => depth += 1,
                '}' => {
                    depth -= 1;
                    if depth == 0 {
                        end = open + k + 1;
                        break;
                    }
                }
                _ => {}
            }
        }
        out.replace_range(at..end, "");
    }
    out
}

/// `a::{b, c::{d, e as f}}` -> `a::b`, `a::c::d`, `a::c::e` (as `(path, name)` pairs).
fn expand_use(tree: &str) -> Vec<(String, String)> {
    let tree: String = tree.split_whitespace().collect::<Vec<_>>().join(" ");
    fn go(prefix: &str, tree: &str, out: &mut Vec<(String, String)>) {
        let tree = tree.trim();
        if tree.is_empty() {
            return;
        }
        if let Some(open) = tree.find('{') {
            let head = tree[..open].trim();
            let inner = &tree[open + 1..tree.rfind('}').unwrap_or(tree.len())];
            let mut depth = 0;
            let mut start = 0;
            let mut parts = Vec::new();
            for (k, ch) in inner.char_indices() {
                match ch {
                    '{' => depth += 1,
                    '}' => depth -= 1,
                    ',' if depth == 0 => {
                        parts.push(&inner[start..k]);
                        start = k + 1;
                    }
                    _ => {}
                }
            }
            parts.push(&inner[start..]);
            for p in parts {
                go(&format!("{prefix}{head}"), p, out);
            }
        } else {
            let (path, alias) = match tree.split_once(" as ") {
                Some((p, a)) => (p.trim(), Some(a.trim())),
                None => (tree, None),
            };
            let full = format!("{prefix}{}", path.replace(' ', ""));
            let full = full.trim_end_matches("::self").to_string();
            let name = alias
                .map(String::from)
                .unwrap_or_else(|| full.rsplit("::").next().unwrap_or("").to_string());
            out.push((full, name));
        }
    }
    let mut out = Vec::new();
    go("", &tree, &mut out);
    out
}

/// The `use` items of `text`: (is `pub`, the tree, its byte range in `text`).
fn use_items(text: &str) -> Vec<(bool, String, std::ops::Range<usize>)> {
    let mut out = Vec::new();
    let mut from = 0;
    while let Some(k) = text[from..].find("use ") {
        let at = from + k;
        from = at + 4;
        if at > 0 && is_ident(text[..at].chars().next_back().unwrap()) {
            continue;
        }
        let Some(end) = text[at..].find(';') else {
            break;
        };
        let before = text[..at].trim_end();
        let public = before.ends_with("pub")
            || (before.ends_with(')') && before.contains("pub("))
                && before
                    .rsplit_once("pub")
                    .is_some_and(|(_, tail)| !tail.contains('\n') && tail.len() < 16);
        out.push((public, text[at + 4..at + end].to_string(), at..at + end + 1));
        from = at + end;
    }
    out
}

type Module = Vec<String>;

struct CrateFiles {
    texts: BTreeMap<Module, String>,
    reexports: BTreeMap<Module, BTreeMap<String, String>>,
}

impl CrateFiles {
    fn read(src: &Path) -> CrateFiles {
        let root_file = if src.join("lib.rs").is_file() {
            "lib.rs"
        } else {
            "main.rs"
        };
        let mut texts = BTreeMap::new();
        fn walk(src: &Path, dir: &Path, root_file: &str, out: &mut BTreeMap<Module, String>) {
            for entry in std::fs::read_dir(dir).unwrap() {
                let path = entry.unwrap().path();
                let rel = path.strip_prefix(src).unwrap();
                if path.is_dir() {
                    if rel != Path::new("bin") {
                        walk(src, &path, root_file, out);
                    }
                    continue;
                }
                if path.extension().is_none_or(|e| e != "rs") {
                    continue;
                }
                let mut module: Module = rel
                    .with_extension("")
                    .components()
                    .map(|c| c.as_os_str().to_string_lossy().to_string())
                    .collect();
                if module.len() == 1 && (module[0] == "lib" || module[0] == "main") {
                    if rel != Path::new(root_file) {
                        continue; // the other crate root (a binary over the library)
                    }
                    module.clear();
                } else if module.last().is_some_and(|m| m == "mod") {
                    module.pop();
                }
                let text = strip_test_modules(&strip_literals(&read(&path)));
                out.insert(module, text);
            }
        }
        walk(src, src, root_file, &mut texts);
        let reexports = texts
            .iter()
            .map(|(m, t)| {
                let names = use_items(t)
                    .into_iter()
                    .filter(|(public, _, _)| *public)
                    .flat_map(|(_, tree, _)| expand_use(&tree))
                    .map(|(path, name)| (name, path))
                    .collect();
                (m.clone(), names)
            })
            .collect();
        CrateFiles { texts, reexports }
    }

    /// The file a path used in `module` refers to (following re-exports), if it is one of
    /// this crate's.
    fn resolve(&self, module: &Module, path: &str, depth: usize) -> Option<Module> {
        let mut segs: Vec<&str> = path.split("::").filter(|s| !s.is_empty()).collect();
        let mut base: Module = match segs.first().copied() {
            Some("crate") => {
                segs.remove(0);
                Vec::new()
            }
            Some("super") => {
                let mut b = module.clone();
                while segs.first() == Some(&"super") {
                    b.pop();
                    segs.remove(0);
                }
                b
            }
            Some("self") => {
                segs.remove(0);
                module.clone()
            }
            Some(first) => {
                let mut child = module.clone();
                child.push(first.to_string());
                if !self.texts.contains_key(&child) {
                    return None;
                }
                module.clone()
            }
            None => return None,
        };
        while let Some(first) = segs.first() {
            let mut child = base.clone();
            child.push(first.to_string());
            if !self.texts.contains_key(&child) {
                break;
            }
            base = child;
            segs.remove(0);
        }
        if let Some(name) = segs.first()
            && depth < 8
            && let Some(target) = self.reexports.get(&base).and_then(|r| r.get(*name))
            && let Some(resolved) = self.resolve(&base, target, depth + 1)
        {
            return Some(resolved);
        }
        Some(base)
    }

    /// `module`'s imports of other files of the crate: its `use` items (re-exports aside:
    /// they pass a name on, they do not use it) and the paths written in its code.
    fn edges(&self) -> BTreeMap<Module, BTreeMap<Module, String>> {
        let mut out = BTreeMap::new();
        for (module, text) in &self.texts {
            let mut paths = Vec::new();
            let mut code = text.clone();
            for (public, tree, span) in use_items(text) {
                if !public {
                    paths.extend(expand_use(&tree).into_iter().map(|(p, _)| p));
                }
                // The use items are read; what is left is code.
                code.replace_range(span.clone(), &" ".repeat(span.len()));
            }
            // Paths in code: `crate::a::b`, `super::x`, `self::y`, and `child::z`.
            let chars: Vec<char> = code.chars().collect();
            let mut i = 0;
            while i < chars.len() {
                if is_ident(chars[i])
                    && (i == 0 || !(is_ident(chars[i - 1]) || chars[i - 1] == ':'))
                {
                    let mut j = i;
                    loop {
                        while j < chars.len() && is_ident(chars[j]) {
                            j += 1;
                        }
                        if chars.get(j) == Some(&':')
                            && chars.get(j + 1) == Some(&':')
                            && chars.get(j + 2).is_some_and(|c| is_ident(*c))
                        {
                            j += 2;
                        } else {
                            break;
                        }
                    }
                    let path: String = chars[i..j].iter().collect();
                    if path.contains("::") {
                        paths.push(path);
                    }
                    i = j.max(i + 1);
                } else {
                    i += 1;
                }
            }
            let mut targets = BTreeMap::new();
            for p in paths {
                if let Some(target) = self.resolve(module, &p, 0)
                    && target != *module
                {
                    targets.entry(target).or_insert(p);
                }
            }
            out.insert(module.clone(), targets);
        }
        out
    }
}

fn module_name(m: &Module) -> String {
    if m.is_empty() {
        "lib".into()
    } else {
        m.join("/")
    }
}

/// A circle in `edges`, if there is one.
fn find_cycle(edges: &BTreeMap<Module, BTreeMap<Module, String>>) -> Option<Vec<(Module, String)>> {
    #[derive(Clone, Copy, PartialEq)]
    enum Mark {
        New,
        Open,
        Done,
    }
    fn visit(
        m: &Module,
        edges: &BTreeMap<Module, BTreeMap<Module, String>>,
        marks: &mut BTreeMap<Module, Mark>,
        stack: &mut Vec<(Module, String)>,
    ) -> Option<Vec<(Module, String)>> {
        marks.insert(m.clone(), Mark::Open);
        for (to, why) in edges.get(m).into_iter().flatten() {
            stack.push((m.clone(), why.clone()));
            match marks.get(to).copied().unwrap_or(Mark::New) {
                Mark::Open => {
                    let start = stack.iter().position(|(n, _)| n == to).unwrap();
                    return Some(stack[start..].to_vec());
                }
                Mark::New => {
                    if let Some(c) = visit(to, edges, marks, stack) {
                        return Some(c);
                    }
                }
                Mark::Done => {}
            }
            stack.pop();
        }
        marks.insert(m.clone(), Mark::Done);
        None
    }
    let mut marks = BTreeMap::new();
    for m in edges.keys() {
        if marks.get(m).copied().unwrap_or(Mark::New) == Mark::New
            && let Some(c) = visit(m, edges, &mut marks, &mut Vec::new())
        {
            return Some(c);
        }
    }
    None
}

#[test]
fn no_file_of_a_crate_imports_another_in_a_circle() {
    let mut problems = Vec::new();
    for krate in crates().keys() {
        let files = CrateFiles::read(&root().join("crates").join(krate).join("src"));
        if let Some(cycle) = find_cycle(&files.edges()) {
            let steps: Vec<String> = cycle
                .iter()
                .map(|(m, why)| format!("{} (`{why}`)", module_name(m)))
                .collect();
            problems.push(format!("{krate}: {} -> back", steps.join(" -> ")));
        }
    }
    assert!(
        problems.is_empty(),
        "import cycles:\n{}",
        problems.join("\n")
    );
}

#[test]
fn the_cycle_check_sees_cycles() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path();
    std::fs::write(src.join("lib.rs"), "//! x\nmod a;\nmod b;\npub use a::A;\n").unwrap();
    std::fs::write(src.join("a.rs"), "//! a\nuse crate::b::B;\npub struct A;\n").unwrap();
    std::fs::write(
        src.join("b.rs"),
        "//! b\n// use crate::a::A; (a comment)\npub struct B(crate::A);\n#[cfg(test)]\nmod tests { use super::*; }\n",
    )
    .unwrap();
    let files = CrateFiles::read(src);
    let cycle = find_cycle(&files.edges()).expect("a -> b -> a through the re-export");
    assert_eq!(cycle.len(), 2);
    std::fs::write(
        src.join("b.rs"),
        "//! b\n/* crate::a::A */ pub struct B(u8, \"crate::a\");\n",
    )
    .unwrap();
    let files = CrateFiles::read(src);
    assert!(find_cycle(&files.edges()).is_none());
}

/// Every `.rs` file below `dir`, appended to `out`.
fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            walk(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

#[test]
fn long_files_say_why() {
    let mut problems = Vec::new();
    let mut files = Vec::new();
    for krate in crates().keys() {
        walk(&root().join("crates").join(krate).join("src"), &mut files);
    }
    walk(&root().join("tests"), &mut files);
    for path in files {
        let text = read(&path);
        let lines = text.lines().count();
        let header: String = text
            .lines()
            .take_while(|l| l.starts_with("//!"))
            .collect::<Vec<_>>()
            .join("\n");
        if lines > 800 && !header.contains("over 800 lines") {
            problems.push(format!(
                "{} has {lines} lines and its `//!` header does not say why it is over 800 lines",
                path.strip_prefix(root()).unwrap_or(&path).display()
            ));
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

// ---------------------------------------------------------------------------------------
// Which robot a body is
// ---------------------------------------------------------------------------------------

/// Where code outside `mfprc-tensegrity` asks whether a config's or robot file's body is a
/// structure (`.structure.is_some()`, `.is_none()`, `.as_ref()?`, a `match` on it), by file.
/// The body is decided where it is built (`mfprc_tensegrity::BodyModel`,
/// `EvalConfig::body_model`); everything else should take the `Body` it gets.
fn structure_questions() -> Vec<String> {
    let mut found = Vec::new();
    for krate in crates().keys().filter(|k| k.as_str() != "tensegrity") {
        let mut files = Vec::new();
        walk(&root().join("crates").join(krate).join("src"), &mut files);
        for path in files {
            let text = strip_test_modules(&strip_literals(&read(&path)));
            let name = path
                .strip_prefix(root())
                .unwrap_or(&path)
                .display()
                .to_string();
            for line in text.lines().filter(|l| asks_which_robot(l)) {
                found.push(format!("{name}: {}", line.trim()));
            }
        }
    }
    found
}

/// Whether a line of code asks if a body is a structure.
fn asks_which_robot(line: &str) -> bool {
    let compact: String = line.split_whitespace().collect();
    [
        ".structure.is_some()",
        ".structure.is_none()",
        ".structure.as_ref()?",
    ]
    .iter()
    .any(|a| compact.contains(a))
        || (compact.starts_with("match") && compact.ends_with("structure{"))
}

/// The count may only go down: the one place left is the CLI's cost estimate, whose model
/// is the six-bar's rates and which times any other body's step against them.
#[test]
fn the_structure_question_is_asked_in_few_places() {
    let found = structure_questions();
    assert!(
        found.len() <= 1,
        "{} places ask which robot a body is (at most 1):\n{}",
        found.len(),
        found.join("\n")
    );
    // The check sees what it looks for, and not a body being built.
    assert!(asks_which_robot("    if config.structure.is_some() {"));
    assert!(asks_which_robot("    match &file.structure {"));
    assert!(!asks_which_robot(
        "    config.structure = file.structure.clone();"
    ));
    assert!(!asks_which_robot(
        "    BodyModel::new(&spec, config.structure.as_ref())"
    ));
}
