//! The shape of `src/math` (issue 32): rooms by concern, each a folder whose module doc says
//! what it may use, dependencies one way only. Read from the sources, outside comments and
//! `#[cfg(test)]` modules: every `crate::math::<room>` a file of another room names, and every
//! `super::<file>` a file names of its own room. A room may name only rooms below it, the
//! files of a room form no circle, and code names items by their room (not by the flat
//! re-exports of `math`, which are for the crates's other layers). Also: no function in
//! `src/` over 120 lines.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The rooms of `src/math`, bottom to top: each may use only those before it.
const ROOMS: [&str; 7] = [
    "geometry", "plan", "error", "build", "methods", "pages", "choice",
];

/// The longest function allowed in `src/`, in lines from its `fn` line to its closing brace.
const MAX_FN_LINES: usize = 120;

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The code of a file without comments (line, block and doc comments), string literals'
/// contents, or the items that `#[cfg(test)]` marks.
fn code_of(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = String::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i..].starts_with(b"//") {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if b[i..].starts_with(b"/*") {
            let mut depth = 0;
            while i < b.len() {
                if b[i..].starts_with(b"/*") {
                    depth += 1;
                    i += 2;
                } else if b[i..].starts_with(b"*/") {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
        } else if b[i] == b'"' {
            out.push('"');
            i += 1;
            while i < b.len() && b[i] != b'"' {
                i += if b[i] == b'\\' { 2 } else { 1 };
            }
            out.push('"');
            i += 1;
        } else {
            out.push(b[i] as char);
            i += 1;
        }
    }
    without_test_items(&out)
}

/// `code` less each item that follows a `#[cfg(test)]` (up to its matching closing brace, or
/// its `;`).
fn without_test_items(code: &str) -> String {
    let mut out = String::new();
    let mut rest = code;
    while let Some(at) = rest.find("#[cfg(test)]") {
        out.push_str(&rest[..at]);
        let item = &rest[at..];
        let mut depth = 0;
        let mut end = item.len();
        for (j, c) in item.char_indices() {
            match c {
                '{' => depth += 1,
                '}' => {
                    depth -= 1;
                    if depth == 0 {
                        end = j + 1;
                        break;
                    }
                }
                ';' if depth == 0 => {
                    end = j + 1;
                    break;
                }
                _ => {}
            }
        }
        rest = &item[end..];
    }
    out.push_str(rest);
    out
}

/// The identifiers that follow each `prefix` in `code` (`super::` gives `x` of `super::x`).
fn names_after<'a>(code: &'a str, prefix: &str) -> Vec<&'a str> {
    let mut out = Vec::new();
    let mut from = 0;
    while let Some(at) = code[from..].find(prefix) {
        let start = from + at;
        let before = code[..start].chars().next_back();
        from = start + prefix.len();
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':') {
            continue;
        }
        let rest = &code[from..];
        if let Some(group) = rest.strip_prefix('{') {
            // `prefix{a, b::c, d}`: a, b and d (one level of braces).
            let group = &group[..group.find('}').unwrap_or(group.len())];
            out.extend(group.split(',').map(|g| ident(g.trim_start())));
        } else {
            out.push(ident(rest));
        }
    }
    out
}

/// The identifier `s` starts with.
fn ident(s: &str) -> &str {
    &s[..s
        .find(|c: char| !(c.is_alphanumeric() || c == '_'))
        .unwrap_or(s.len())]
}

/// A file of `src/math`: its room (`None` for `math/mod.rs`) and its name within the room.
struct MathFile {
    path: PathBuf,
    room: Option<String>,
    name: String,
    code: String,
}

fn math_files() -> Vec<MathFile> {
    let math = src().join("math");
    let mut paths = Vec::new();
    rust_files(&math, &mut paths);
    assert!(
        paths.len() > ROOMS.len(),
        "no files found under {}",
        math.display()
    );
    paths
        .into_iter()
        .map(|path| {
            let rel: Vec<String> = path
                .strip_prefix(&math)
                .expect("under math")
                .components()
                .map(|c| c.as_os_str().to_string_lossy().into_owned())
                .collect();
            let (room, name) = match rel.as_slice() {
                [f] => (None, f.trim_end_matches(".rs").to_string()),
                [r, f] => (Some(r.clone()), f.trim_end_matches(".rs").to_string()),
                _ => panic!("{}: math's rooms hold files, not folders", path.display()),
            };
            let code = code_of(&std::fs::read_to_string(&path).expect("readable"));
            MathFile {
                path,
                room,
                name,
                code,
            }
        })
        .collect()
}

/// A circle in `edges` (each node's successors), as the nodes along it, if there is one.
fn circle(edges: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        n: &str,
        edges: &BTreeMap<String, BTreeSet<String>>,
        path: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) -> Option<Vec<String>> {
        if let Some(i) = path.iter().position(|p| p == n) {
            let mut c = path[i..].to_vec();
            c.push(n.to_string());
            return Some(c);
        }
        if done.contains(n) {
            return None;
        }
        path.push(n.to_string());
        for m in edges.get(n).into_iter().flatten() {
            if let Some(c) = visit(m, edges, path, done) {
                return Some(c);
            }
        }
        path.pop();
        done.insert(n.to_string());
        None
    }
    let mut done = BTreeSet::new();
    for n in edges.keys() {
        if let Some(c) = visit(n, edges, &mut Vec::new(), &mut done) {
            return Some(c);
        }
    }
    None
}

/// Every way `src/math` breaks its rooms' rule, one line each.
fn room_violations(files: &[MathFile]) -> Vec<String> {
    let rank = |r: &str| ROOMS.iter().position(|x| *x == r);
    let mut bad = Vec::new();
    let mut within: BTreeMap<String, BTreeMap<String, BTreeSet<String>>> = BTreeMap::new();
    for f in files {
        let file = f.path.display();
        for name in names_after(&f.code, "crate::math::") {
            let (Some(room), Some(to)) = (&f.room, rank(name)) else {
                if rank(name).is_none() && f.room.is_some() {
                    bad.push(format!(
                        "{file}: names crate::math::{name}, not an item's room (one of {ROOMS:?})"
                    ));
                }
                continue;
            };
            let from = rank(room).unwrap_or_else(|| panic!("{file}: room {room} not in ROOMS"));
            if to > from {
                bad.push(format!(
                    "{file}: room {room} uses crate::math::{name}, a room above it (order {ROOMS:?})"
                ));
            }
        }
        let Some(room) = &f.room else { continue };
        let graph = within.entry(room.clone()).or_default();
        graph.entry(f.name.clone()).or_default();
        for name in names_after(&f.code, "super::") {
            if name == "super" {
                bad.push(format!(
                    "{file}: super::super:: (name the room: crate::math::...)"
                ));
            } else if !name.is_empty() && f.name != "mod" {
                graph
                    .entry(f.name.clone())
                    .or_default()
                    .insert(name.to_string());
            }
        }
    }
    for r in ROOMS {
        let Some(m) = files
            .iter()
            .find(|f| f.room.as_deref() == Some(r) && f.name == "mod")
        else {
            bad.push(format!("room {r}: no math/{r}/mod.rs"));
            continue;
        };
        let doc = std::fs::read_to_string(&m.path).expect("readable");
        if !doc.starts_with("//!") || !doc.contains("May use") {
            bad.push(format!(
                "{}: no module doc saying what it may use",
                m.path.display()
            ));
        }
    }
    for (room, graph) in &within {
        // Only the room's own files count (`super::*` in a test module is gone with it).
        let files_of: BTreeSet<String> = graph.keys().cloned().collect();
        let graph: BTreeMap<String, BTreeSet<String>> = graph
            .iter()
            .map(|(k, v)| (k.clone(), v.intersection(&files_of).cloned().collect()))
            .collect();
        if let Some(c) = circle(&graph) {
            bad.push(format!(
                "room {room}: files in a circle: {}",
                c.join(" -> ")
            ));
        }
    }
    bad
}

#[test]
fn math_rooms_depend_one_way_without_circles() {
    let files = math_files();
    let bad = room_violations(&files);
    assert!(
        bad.is_empty(),
        "src/math breaks its rooms' rule:\n{}",
        bad.join("\n")
    );
}

#[test]
fn a_circle_is_found() {
    let edges: BTreeMap<String, BTreeSet<String>> = [("a", "b"), ("b", "c"), ("c", "a")]
        .into_iter()
        .map(|(k, v)| (k.to_string(), BTreeSet::from([v.to_string()])))
        .collect();
    assert_eq!(circle(&edges).map(|c| c.len()), Some(4));
    let code = code_of("use super::x; // super::y\n#[cfg(test)]\nmod tests { use super::z; }\n");
    assert_eq!(names_after(&code, "super::"), ["x"]);
    assert_eq!(names_after("use super::{a, b::c};", "super::"), ["a", "b"]);
}

/// Each function of `text` longer than [`MAX_FN_LINES`]: its name and length, counted from
/// its `fn` line to the closing brace at the same indent.
fn long_functions(text: &str) -> Vec<(String, usize)> {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        let trimmed = line.trim_start();
        let indent = &line[..line.len() - trimmed.len()];
        let mut words = trimmed.split_whitespace().peekable();
        while words
            .peek()
            .is_some_and(|w| w.starts_with("pub") || ["const", "async", "unsafe"].contains(w))
        {
            words.next();
        }
        if words.next() != Some("fn") {
            continue;
        }
        let name: String = words
            .next()
            .unwrap_or("")
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        // The signature ends at the first line ending in `{` (a body), `;` or `}` (one line).
        let Some(open) = (i..lines.len()).find(|&j| {
            let l = lines[j].trim_end();
            l.ends_with('{') || l.ends_with(';') || l.ends_with('}')
        }) else {
            continue;
        };
        if !lines[open].trim_end().ends_with('{') {
            continue;
        }
        let close = format!("{indent}}}");
        let end = (open + 1..lines.len())
            .find(|&j| lines[j].trim_end() == close)
            .unwrap_or(lines.len() - 1);
        if end - i + 1 > MAX_FN_LINES {
            out.push((name, end - i + 1));
        }
    }
    out
}

#[test]
fn no_function_in_src_tests_or_benches_is_over_120_lines() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut paths = Vec::new();
    for dir in ["src", "tests", "benches"] {
        let before = paths.len();
        rust_files(&root.join(dir), &mut paths);
        assert!(
            paths.len() > before,
            "no sources found under {}",
            root.join(dir).display()
        );
    }
    let long: Vec<String> = paths
        .iter()
        .flat_map(|p| {
            let text = std::fs::read_to_string(p).expect("readable");
            long_functions(&text)
                .into_iter()
                .map(move |(name, n)| format!("{}: fn {name}: {n} lines", p.display()))
        })
        .collect();
    assert!(
        long.is_empty(),
        "functions over {MAX_FN_LINES} lines (split them into named helpers):\n{}",
        long.join("\n")
    );
}
