//! ARCHITECTURE.md stays a true map of the code.
//!
//! - Every test it cites exists: a citation is an inline code span
//!   `` `path: fn_name` `` (the path from the workspace root, a `.rs` or a
//!   `.py` file), and the file must hold that test (`#[test] fn fn_name` in
//!   Rust, `def test_…` in Python). A code span that looks like a citation
//!   but does not parse as one is an error, so a citation cannot drop out
//!   of the check by a typo or a line break.
//! - Every path it names in the repository exists.
//! - Its code map has a section for every crate folder under `crates/`, for
//!   `python/`, `xtask` and `tests`.
//! - It has at most 300 lines: a map, not a catalogue.

use std::path::{Path, PathBuf};

/// The most lines ARCHITECTURE.md may have.
const MAX_LINES: usize = 300;

/// Folders of the workspace root whose paths ARCHITECTURE.md may name.
const ROOTS: [&str; 8] =
    ["crates/", "tests/", "python/", "xtask/", "docs/", "examples/", "scenarios/", ".cargo/"];

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn architecture() -> String {
    let path = workspace().join("ARCHITECTURE.md");
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The inline code spans of a Markdown text (fenced blocks skipped).
fn code_spans(text: &str) -> Vec<String> {
    let mut prose = String::new();
    let mut fenced = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
        } else if !fenced {
            prose.push_str(line);
            prose.push('\n');
        }
    }
    prose.split('`').skip(1).step_by(2).map(str::to_owned).collect()
}

/// `Some((path, name))` if `span` is a citation `path: name`.
fn citation(span: &str) -> Option<(&str, &str)> {
    let (path, name) = span.split_once(": ")?;
    let path_ok = (path.ends_with(".rs") || path.ends_with(".py"))
        && path.chars().all(|c| c.is_ascii_alphanumeric() || "/._-".contains(c));
    let name_ok = name.starts_with(|c: char| c.is_ascii_lowercase() || c == '_')
        && name.chars().all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_');
    (path_ok && name_ok).then_some((path, name))
}

/// Whether a span was meant as a citation (names a source file and a colon).
fn looks_like_citation(span: &str) -> bool {
    span.contains(".rs:") || span.contains(".py:")
}

/// Whether `text` (a Rust file) defines `name` as a test: `fn name(` with a
/// `#[test]` among the attributes and comments right above it.
fn has_rust_test(text: &str, name: &str) -> bool {
    let lines: Vec<&str> = text.lines().collect();
    let decl = format!("fn {name}(");
    let public = format!("pub {decl}");
    lines.iter().enumerate().any(|(i, line)| {
        let l = line.trim_start();
        if !(l.starts_with(&decl) || l.starts_with(&public)) {
            return false;
        }
        lines[..i]
            .iter()
            .rev()
            .map(|l| l.trim_start())
            .take_while(|l| l.starts_with("#[") || l.starts_with("//"))
            .any(|l| l.starts_with("#[test]"))
    })
}

/// Whether `text` (a Python file) defines the pytest test `name`.
fn has_python_test(text: &str, name: &str) -> bool {
    let decl = format!("def {name}(");
    name.starts_with("test_") && text.lines().any(|l| l.starts_with(&decl))
}

#[test]
fn architecture_md_names_only_tests_that_exist() {
    let text = architecture();
    let mut cited = 0;
    let mut bad = Vec::new();
    for span in code_spans(&text) {
        if !looks_like_citation(&span) {
            continue;
        }
        let Some((path, name)) = citation(&span) else {
            bad.push(format!("`{span}`: not a citation `path: fn_name` on one line"));
            continue;
        };
        cited += 1;
        let file = workspace().join(path);
        let Ok(source) = std::fs::read_to_string(&file) else {
            bad.push(format!("`{span}`: no file {path}"));
            continue;
        };
        let found = if path.ends_with(".py") {
            has_python_test(&source, name)
        } else {
            has_rust_test(&source, name)
        };
        if !found {
            bad.push(format!("`{span}`: {path} has no test `{name}`"));
        }
    }
    assert!(cited >= 20, "only {cited} tests cited: is the citation format still `path: fn_name`?");
    assert!(bad.is_empty(), "ARCHITECTURE.md cites tests that do not exist:\n{}", bad.join("\n"));
}

#[test]
fn architecture_md_names_only_paths_that_exist() {
    let text = architecture();
    let mut checked = 0;
    let mut missing = Vec::new();
    for span in code_spans(&text) {
        let path = citation(&span).map_or(span.as_str(), |(p, _)| p);
        // Placeholders such as `crates/<crate>/benches` name no one path.
        if !ROOTS.iter().any(|r| path.starts_with(r)) || path.contains(['<', ' ', '*']) {
            continue;
        }
        checked += 1;
        if !workspace().join(path).exists() {
            missing.push(path.to_owned());
        }
    }
    assert!(checked >= 10, "only {checked} paths checked");
    assert!(
        missing.is_empty(),
        "ARCHITECTURE.md names paths that do not exist:\n{}",
        missing.join("\n")
    );
}

#[test]
fn every_crate_has_a_section_in_the_code_map() {
    let text = architecture();
    let start = text.find("\n## Code map").expect("ARCHITECTURE.md has a `## Code map`");
    let map = &text[start + 1..];
    let map = &map[..map[1..].find("\n## ").map_or(map.len(), |end| end + 1)];
    let sections: Vec<String> =
        map.lines().filter(|l| l.starts_with("### ")).flat_map(code_spans).collect();
    let mut wanted: Vec<String> = std::fs::read_dir(workspace().join("crates"))
        .unwrap()
        .flatten()
        .filter(|e| e.path().join("Cargo.toml").is_file())
        .map(|e| format!("crates/{}", e.file_name().to_string_lossy()))
        .collect();
    assert!(wanted.len() >= 10, "only {} crates found", wanted.len());
    wanted.extend(["python/", "xtask", "tests"].map(String::from));
    let missing: Vec<&String> = wanted.iter().filter(|w| !sections.contains(w)).collect();
    assert!(missing.is_empty(), "the code map of ARCHITECTURE.md has no section for {missing:?}");
}

#[test]
fn architecture_md_stays_a_map() {
    let lines = architecture().lines().count();
    assert!(lines <= MAX_LINES, "ARCHITECTURE.md has {lines} lines, more than {MAX_LINES}");
}
