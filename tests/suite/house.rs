//! The house has no import cycle: the modules of `src/`, at every level
//! (the top-level rooms, and the children of any one module), form a
//! directed acyclic graph of `crate::…` and `super::…` paths. A module may
//! use its parent's items (`super::x` from a child is not an edge between
//! siblings); tests inside a file (`#[cfg(test)] mod …`) may reach anywhere.
//! The same check, with file and function lengths, is
//! `scripts/house-check.sh`.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

fn rs_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().filter_map(Result::ok) {
        let p = e.path();
        if p.is_dir() {
            rs_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The module path of a file (`src/a/b.rs` and `src/a/b/mod.rs` → [a, b]).
fn module_of(file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src()).unwrap().with_extension("");
    let mut m: Vec<String> = rel.iter().map(|s| s.to_string_lossy().into_owned()).collect();
    if m.last().is_some_and(|l| l == "mod") {
        m.pop();
    }
    if m == ["lib"] || m == ["main"] {
        m.clear();
    }
    m
}

/// The code with comments, strings and char literals blanked.
fn strip(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < b.len() {
        if b[i..].starts_with(b"//") {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if b[i..].starts_with(b"/*") {
            let mut depth = 0;
            loop {
                if b[i..].starts_with(b"/*") {
                    depth += 1;
                    i += 2;
                } else if b[i..].starts_with(b"*/") {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else if i >= b.len() {
                    break;
                } else {
                    i += 1;
                }
            }
        } else if b[i] == b'r' && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_')) && {
            let h = b[i + 1..].iter().take_while(|&&c| c == b'#').count();
            b.get(i + 1 + h) == Some(&b'"')
        } {
            let h = b[i + 1..].iter().take_while(|&&c| c == b'#').count();
            let end: Vec<u8> = std::iter::once(b'"').chain(std::iter::repeat_n(b'#', h)).collect();
            let mut j = i + 2 + h;
            while j < b.len() && !b[j..].starts_with(&end) {
                j += 1;
            }
            out.push_str("\"\"");
            i = j + end.len();
        } else if b[i] == b'"' {
            let mut j = i + 1;
            while j < b.len() && b[j] != b'"' {
                j += if b[j] == b'\\' { 2 } else { 1 };
            }
            out.push_str("\"\"");
            i = j + 1;
        } else if b[i] == b'\'' && (b.get(i + 2) == Some(&b'\'') || (b.get(i + 1) == Some(&b'\\'))) {
            // a char literal ('x' or '\n', '\u{..}'); a lifetime has no closing quote
            let mut j = i + 1;
            if b[j] == b'\\' {
                j += 2;
            }
            while j < b.len() && b[j] != b'\'' {
                j += 1;
            }
            out.push_str("' '");
            i = j + 1;
        } else {
            let c = text[i..].chars().next().unwrap();
            out.push(c);
            i += c.len_utf8();
        }
    }
    out
}

fn ident_path(s: &str) -> Vec<String> {
    let mut segs = Vec::new();
    let mut rest = s;
    loop {
        let n = rest
            .find(|c: char| !(c.is_alphanumeric() || c == '_'))
            .unwrap_or(rest.len());
        if n == 0 {
            break;
        }
        segs.push(rest[..n].to_string());
        rest = &rest[n..];
        match rest.strip_prefix("::") {
            Some(r) if r.starts_with(|c: char| c.is_alphanumeric() || c == '_') => rest = r,
            _ => break,
        }
    }
    segs
}

/// The paths named in a `{…}` group of a `use`, each with `prefix`.
fn group(body: &str, prefix: &[String], out: &mut Vec<Vec<String>>) {
    let (mut depth, mut item, mut items) = (0, String::new(), Vec::new());
    for c in body.chars() {
        match c {
            '{' => depth += 1,
            '}' => depth -= 1,
            _ => {}
        }
        if c == ',' && depth == 0 {
            items.push(std::mem::take(&mut item));
        } else {
            item.push(c);
        }
    }
    items.push(item);
    for it in items {
        let it = it.trim();
        let head = ident_path(it);
        if head.is_empty() {
            continue;
        }
        let mut p = prefix.to_vec();
        p.extend(head.iter().cloned());
        out.push(p.clone());
        let joined = head.join("::");
        if let Some(inner) = it.strip_prefix(&joined).and_then(|r| r.strip_prefix("::{")) {
            group(&inner[..inner.rfind('}').unwrap_or(inner.len())], &p, out);
        }
    }
}

/// Absolute module paths a file's code names through `crate::` or `super::`.
fn refs(code: &str, module: &[String]) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let mut i = 0;
    while let Some(k) = code[i..].find("::") {
        let at = i + k;
        i = at + 2;
        let before = &code[..at];
        let word_start = before
            .rfind(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':'))
            .map_or(0, |p| p + 1);
        let word = &code[word_start..at];
        // only the first `::` after `crate` or a run of `super`s
        let prefix: Vec<String> = if word == "crate" {
            vec![]
        } else if word == "super" || word.ends_with("::super") && word.split("::").all(|s| s == "super") {
            let ups = word.split("::").count();
            if word_start > 0 && code[..word_start].ends_with("::") {
                continue;
            }
            module[..module.len().saturating_sub(ups)].to_vec()
        } else {
            continue;
        };
        let rest = &code[at + 2..];
        if let Some(r) = rest.strip_prefix('{') {
            let mut depth = 1;
            let end = r
                .char_indices()
                .find(|&(_, c)| {
                    match c {
                        '{' => depth += 1,
                        '}' => depth -= 1,
                        _ => {}
                    }
                    depth == 0
                })
                .map_or(r.len(), |(p, _)| p);
            group(&r[..end], &prefix, &mut out);
        } else if rest.starts_with("super") {
            continue; // `super::super::…`: handled from the first `super`
        } else {
            let mut p = prefix;
            p.extend(ident_path(rest));
            out.push(p);
        }
    }
    out
}

/// Edges (from, to) between the children of one module, with the files that make them.
type Edges = BTreeMap<(String, String), BTreeSet<String>>;

/// For each parent module, the edges between its children.
fn edges() -> BTreeMap<Vec<String>, Edges> {
    let mut files = Vec::new();
    rs_files(&src(), &mut files);
    let modules: BTreeSet<Vec<String>> = files.iter().map(|f| module_of(f)).collect();
    let mut edges: BTreeMap<Vec<String>, Edges> = BTreeMap::new();
    for f in &files {
        let module = module_of(f);
        if module.is_empty() {
            continue;
        }
        let mut code = strip(&std::fs::read_to_string(f).unwrap());
        // the unit tests of a file may reach anywhere
        if let Some(t) = code.find("#[cfg(test)]\nmod ") {
            code.truncate(t);
        }
        for mut r in refs(&code, &module) {
            while !r.is_empty() && !modules.contains(&r) {
                r.pop();
            }
            let k = module.iter().zip(&r).take_while(|(a, b)| a == b).count();
            if k < module.len() && k < r.len() {
                let name = f.strip_prefix(src()).unwrap().display().to_string();
                edges
                    .entry(module[..k].to_vec())
                    .or_default()
                    .entry((module[k].clone(), r[k].clone()))
                    .or_default()
                    .insert(name);
            }
        }
    }
    edges
}

/// The cycles (strongly connected sets of more than one node) of a graph.
fn cycles(es: &Edges) -> Vec<Vec<String>> {
    let nodes: BTreeSet<&String> = es.keys().flat_map(|(a, b)| [a, b]).collect();
    let reach = |from: &String| {
        let mut seen = BTreeSet::new();
        let mut stack = vec![from.clone()];
        while let Some(v) = stack.pop() {
            for (a, b) in es.keys() {
                if *a == v && seen.insert(b.clone()) {
                    stack.push(b.clone());
                }
            }
        }
        seen
    };
    let reach: BTreeMap<&String, BTreeSet<String>> = nodes.iter().map(|n| (*n, reach(n))).collect();
    let mut out: Vec<Vec<String>> = Vec::new();
    for n in &nodes {
        if !reach[n].contains(*n) {
            continue;
        }
        let comp: Vec<String> = nodes
            .iter()
            .filter(|m| reach[n].contains(**m) && reach[*m].contains(*n))
            .map(|m| (*m).clone())
            .collect();
        if !out.contains(&comp) {
            out.push(comp);
        }
    }
    out
}

#[test]
fn no_module_imports_its_way_back_to_itself() {
    let all = edges();
    assert!(
        all.get(&vec![]).is_some_and(|e| e.len() > 20),
        "the parser found too few edges between the top-level modules: {:?}",
        all.get(&vec![])
    );
    let mut found = Vec::new();
    for (parent, es) in &all {
        for comp in cycles(es) {
            let via: Vec<String> = es
                .iter()
                .filter(|((a, b), _)| comp.contains(a) && comp.contains(b))
                .map(|((a, b), files)| format!("{a}->{b} ({})", files.iter().cloned().collect::<Vec<_>>().join(", ")))
                .collect();
            let at = if parent.is_empty() {
                "crate".to_string()
            } else {
                parent.join("::")
            };
            found.push(format!("{at}: {} via {}", comp.join(" <-> "), via.join("; ")));
        }
    }
    assert!(
        found.is_empty(),
        "import cycles (move the shared item to the lower module):\n{}",
        found.join("\n")
    );
}

#[test]
fn the_parser_sees_the_paths_a_cycle_is_made_of() {
    // A constructed pair of modules that name each other, in every form
    // the house uses: a grouped `use`, a nested group, an inline path, and
    // `super::` from a child; comments and strings are not code.
    let m = vec!["a".to_string(), "x".to_string()];
    let code = strip(
        "use crate::{b::{C, d::E}, f};\n// crate::g::H\nlet s = \"crate::h\";\nfn k() { crate::i::j(); super::y::Z }",
    );
    let r = refs(&code, &m);
    let has = |p: &[&str]| r.iter().any(|x| x == p);
    assert!(
        has(&["b"]) && has(&["b", "C"]) && has(&["b", "d", "E"]) && has(&["f"]),
        "{r:?}"
    );
    assert!(has(&["i", "j"]) && has(&["a", "y", "Z"]), "{r:?}");
    assert!(!r.iter().any(|x| x[0] == "g" || x[0] == "h"), "{r:?}");
    let mut es = BTreeMap::new();
    es.insert(("p".to_string(), "q".to_string()), BTreeSet::new());
    es.insert(("q".to_string(), "r".to_string()), BTreeSet::new());
    assert!(cycles(&es).is_empty());
    es.insert(("r".to_string(), "p".to_string()), BTreeSet::new());
    assert_eq!(
        cycles(&es),
        vec![vec!["p".to_string(), "q".to_string(), "r".to_string()]]
    );
}
