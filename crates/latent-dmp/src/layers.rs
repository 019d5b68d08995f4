//! The layering of `docs/ARCHITECTURE.md`, checked on the sources: every `crate::…` and
//! escaping `super::…` path in the code of a module (comments, strings and `#[cfg(test)]`
//! modules left out) names a module its row of the table "Who may import whom" allows. The
//! table is read from the document itself, so the document and the check cannot disagree.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The crate's source folder.
fn src_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// Every `.rs` file under `dir`, sorted.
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

/// The module path of a source file (`latent/gplvm/mod.rs` → `["latent", "gplvm"]`).
fn module_of(rel: &Path) -> Vec<String> {
    let mut parts: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    let last = parts.pop().expect("a file name");
    let stem = last.trim_end_matches(".rs");
    if stem != "mod" && stem != "lib" {
        parts.push(stem.to_string());
    }
    parts
}

/// `src` without comments, string and character literals (replaced by spaces, lines kept).
fn code_only(src: &str) -> String {
    let b: Vec<char> = src.chars().collect();
    let mut out = String::with_capacity(src.len());
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        let next = b.get(i + 1).copied();
        if c == '/' && next == Some('/') {
            while i < b.len() && b[i] != '\n' {
                i += 1;
            }
        } else if c == '/' && next == Some('*') {
            let mut depth = 0;
            while i < b.len() {
                if b[i] == '/' && b.get(i + 1) == Some(&'*') {
                    depth += 1;
                    i += 2;
                } else if b[i] == '*' && b.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    if b[i] == '\n' {
                        out.push('\n');
                    }
                    i += 1;
                }
            }
        } else if c == 'r' && (next == Some('"') || next == Some('#')) && !ident_before(&b, i) {
            // Raw string r"…" or r#"…"#.
            let mut j = i + 1;
            let mut hashes = 0;
            while b.get(j) == Some(&'#') {
                hashes += 1;
                j += 1;
            }
            if b.get(j) != Some(&'"') {
                out.push(c);
                i += 1;
                continue;
            }
            j += 1;
            loop {
                if j >= b.len() {
                    break;
                }
                if b[j] == '"' && (0..hashes).all(|h| b.get(j + 1 + h) == Some(&'#')) {
                    j += 1 + hashes;
                    break;
                }
                if b[j] == '\n' {
                    out.push('\n');
                }
                j += 1;
            }
            out.push_str("\"\"");
            i = j;
        } else if c == '"' {
            i += 1;
            while i < b.len() && b[i] != '"' {
                if b[i] == '\\' {
                    i += 1;
                } else if b[i] == '\n' {
                    out.push('\n');
                }
                i += 1;
            }
            out.push_str("\"\"");
            i += 1;
        } else if c == '\'' {
            // A character literal ('x', '\n', '\u{..}'), not a lifetime.
            let close = if next == Some('\\') {
                (i + 2..b.len().min(i + 12)).find(|&j| b[j] == '\'')
            } else if b.get(i + 2) == Some(&'\'') {
                Some(i + 2)
            } else {
                None
            };
            match close {
                Some(j) => {
                    out.push_str("' '");
                    i = j + 1;
                }
                None => {
                    out.push(c);
                    i += 1;
                }
            }
        } else {
            out.push(c);
            i += 1;
        }
    }
    out
}

fn ident_before(b: &[char], i: usize) -> bool {
    i > 0 && (b[i - 1].is_alphanumeric() || b[i - 1] == '_')
}

/// `code` without the `#[cfg(test)]` modules (their braces matched).
fn without_test_modules(code: &str) -> String {
    let mut out = String::new();
    let mut rest = code;
    while let Some(k) = rest.find("#[cfg(test)]") {
        out.push_str(&rest[..k]);
        let after = &rest[k..];
        let Some(open) = after.find(['{', ';']) else {
            break;
        };
        if !after[..open].contains("mod ") || after.as_bytes()[open] == b';' {
            // Not an inline test module (a `#[cfg(test)] mod x;` or an item): keep going.
            out.push_str(&after[..open + 1]);
            rest = &after[open + 1..];
            continue;
        }
        let mut depth = 0usize;
        let mut end = after.len();
        for (j, ch) in after[open..].char_indices() {
            match ch {
                '{' => depth += 1,
                '}' => {
                    depth -= 1;
                    if depth == 0 {
                        end = open + j + 1;
                        break;
                    }
                }
                _ => {}
            }
        }
        rest = &after[end..];
    }
    out.push_str(rest);
    out
}

/// Identifier at the start of `s`.
fn ident(s: &str) -> &str {
    let end = s
        .find(|c: char| !(c.is_alphanumeric() || c == '_'))
        .unwrap_or(s.len());
    &s[..end]
}

/// Top-level modules and `top::sub` paths named by `code`, a file of module `module`:
/// `crate::a::b`, `crate::{a::x, b}`, and `super::…` chains that leave the file's module.
fn referenced(code: &str, module: &[String]) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let bytes = code.as_bytes();
    let word_start = |k: usize| {
        k == 0
            || !(bytes[k - 1].is_ascii_alphanumeric()
                || bytes[k - 1] == b'_'
                || bytes[k - 1] == b':')
    };
    // crate::…
    let mut from = 0;
    while let Some(k) = code[from..].find("crate::") {
        let at = from + k;
        from = at + 7;
        if !word_start(at) {
            continue;
        }
        paths_after(&code[at + 7..], &[], &mut out);
    }
    // super::…
    let mut from = 0;
    while let Some(k) = code[from..].find("super::") {
        let at = from + k;
        if !word_start(at) {
            from = at + 7;
            continue;
        }
        let mut rest = &code[at..];
        let mut ups = 0;
        while let Some(r) = rest.strip_prefix("super::") {
            ups += 1;
            rest = r;
        }
        from = code.len() - rest.len();
        if ups <= module.len() {
            let base = &module[..module.len() - ups];
            paths_after(rest, base, &mut out);
        }
    }
    out
}

/// The paths of `rest` (the text after `crate::` or a resolved `super::` chain with the
/// module path `base`), as `top` and `top::sub`.
fn paths_after(rest: &str, base: &[String], out: &mut BTreeSet<String>) {
    if let Some(group) = rest.strip_prefix('{') {
        // Split the group at top-level commas.
        let mut depth = 0usize;
        let mut start = 0;
        for (j, ch) in group.char_indices() {
            match ch {
                '{' => depth += 1,
                '}' if depth == 0 => {
                    paths_after(group[start..j].trim(), base, out);
                    return;
                }
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    paths_after(group[start..j].trim(), base, out);
                    start = j + 1;
                }
                _ => {}
            }
        }
        return;
    }
    let first = ident(rest);
    if first.is_empty() || first == "self" {
        if !base.is_empty() {
            out.insert(base.join("::"));
        }
        return;
    }
    let mut path: Vec<String> = base.to_vec();
    path.push(first.to_string());
    let after = &rest[first.len()..];
    if let Some(r) = after.strip_prefix("::") {
        let second = ident(r);
        // `crate::a::{x, y}`: only the top module `a` is recorded.
        if !second.is_empty() {
            path.push(second.to_string());
        }
    }
    out.insert(path[0].clone());
    if path.len() >= 2 {
        out.insert(format!("{}::{}", path[0], path[1]));
    }
}

/// The table "Who may import whom" of docs/ARCHITECTURE.md: module (or `module::sub`) →
/// the modules it may import.
fn allowed_imports() -> BTreeMap<String, BTreeSet<String>> {
    let doc = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/ARCHITECTURE.md");
    let text = std::fs::read_to_string(&doc).unwrap_or_else(|e| panic!("{}: {e}", doc.display()));
    let section = text
        .split("## Who may import whom")
        .nth(1)
        .expect("docs/ARCHITECTURE.md has a section \"Who may import whom\"");
    let section = section.split("\n## ").next().unwrap_or(section);
    let ticked = |s: &str| -> Vec<String> {
        s.split('`')
            .skip(1)
            .step_by(2)
            .map(|x| x.trim().to_string())
            .filter(|x| !x.is_empty())
            .collect()
    };
    let mut table = BTreeMap::new();
    for line in section.lines().filter(|l| l.trim_start().starts_with('|')) {
        let cells: Vec<&str> = line.trim().trim_matches('|').split('|').collect();
        if cells.len() < 2 || cells[0].contains("---") || !cells[0].contains('`') {
            continue;
        }
        let allowed: BTreeSet<String> = ticked(cells[1]).into_iter().collect();
        for m in ticked(cells[0]) {
            table.insert(m, allowed.clone());
        }
    }
    assert!(
        table.len() > 5,
        "the table of docs/ARCHITECTURE.md could not be read"
    );
    table
}

/// Every arrow of the crate that the table does not allow, as `file: a -> b` lines.
fn violations() -> Vec<String> {
    let table = allowed_imports();
    let src = src_dir();
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let modules: BTreeSet<String> = files
        .iter()
        .map(|f| module_of(f.strip_prefix(&src).expect("under src")))
        .filter(|m| !m.is_empty())
        .flat_map(|m| {
            let top = m[0].clone();
            let sub = m.get(1).map(|s| format!("{top}::{s}"));
            std::iter::once(top).chain(sub)
        })
        .collect();
    let mut bad = Vec::new();
    for f in &files {
        let rel = f.strip_prefix(&src).expect("under src");
        let module = module_of(rel);
        let Some(top) = module.first() else {
            continue; // lib.rs: the crate root declares and re-exports.
        };
        if top == "layers" {
            continue;
        }
        // The most specific row: `top::sub` before `top`.
        let key = module
            .get(1)
            .map(|s| format!("{top}::{s}"))
            .filter(|k| table.contains_key(k))
            .unwrap_or_else(|| top.clone());
        let Some(allowed) = table.get(&key) else {
            bad.push(format!(
                "{}: module `{key}` has no row in the table",
                rel.display()
            ));
            continue;
        };
        let text = std::fs::read_to_string(f).expect("readable source");
        let code = without_test_modules(&code_only(&text));
        for r in referenced(&code, &module) {
            // The crate root re-exports `Sequences` and `SequenceError`.
            let r = match r.as_str() {
                "Sequences" | "SequenceError" => "sequences".to_string(),
                _ => r,
            };
            let Some((r_top, _)) = r.split_once("::") else {
                // A top-level module: judged unless it is the file's own.
                if r != *top && !allowed.contains(&r) {
                    bad.push(format!("{}: {key} -> {r}", rel.display()));
                }
                continue;
            };
            // `top::sub`: only a submodule row restricts the siblings of its own module.
            if key.contains("::")
                && r_top == top
                && r != key
                && modules.contains(&r)
                && !allowed.contains(&r)
            {
                bad.push(format!("{}: {key} -> {r}", rel.display()));
            }
        }
    }
    bad
}

#[test]
fn every_import_is_allowed_by_the_architecture_table() {
    let bad = violations();
    assert!(
        bad.is_empty(),
        "imports that docs/ARCHITECTURE.md (\"Who may import whom\") does not allow:\n{}",
        bad.join("\n")
    );
}

#[test]
fn the_check_sees_crate_and_super_paths() {
    let code = code_only(
        "use crate::{data::X, gp::{a, b}};\n// crate::pipeline\nlet s = \"crate::eval\";\n\
         use super::super::latent::Y; fn f() { crate::dmp::g() }",
    );
    let m = vec!["init".to_string(), "lle".to_string()];
    let r = referenced(&code, &m);
    for want in ["data", "gp", "dmp", "latent"] {
        assert!(r.contains(want), "{want} missing from {r:?}");
    }
    assert!(!r.contains("pipeline") && !r.contains("eval"), "{r:?}");
    let t = without_test_modules("a\n#[cfg(test)]\nmod tests { use crate::x; { } }\nb");
    assert!(!t.contains("crate::x") && t.contains('b'), "{t}");
}
