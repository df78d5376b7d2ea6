//! Tidy checks of what the documentation claims about the code itself.
//!
//! - The library crates below `sim` (`polytope`, `invariant`, `dualqp`,
//!   `mpc`, `anytime`) do no I/O and print nothing: no `std::fs`, `std::io`
//!   streams, `print!`/`println!`/`eprint!`/`eprintln!`/`dbg!` in their
//!   `src/` (tests and benches may).
//! - The workspace's `rust-version` is at least the highest `rust-version`
//!   any locked dependency declares (from `cargo metadata`).
//! - No crate of the workspace links a native library; the Python extension
//!   (`python/`, its own workspace, where pyo3 links to Python) is outside
//!   it, and its lock pins the very versions of the root lock for every
//!   package the two share.
//! - The documentation build and the Python extension's build resolve each
//!   package they share with the test build with the test build's features
//!   (so CI compiles each once; `tests/Cargo.toml` names the union).
//! - One crate, one name stem: every member's folder, package name (without
//!   the `anytime-rmpc-` prefix of the published crates) and library name
//!   agree, with one exception, the C library of `anytime-rmpc-ffi`
//!   (`anytime_rmpc`: `libffi` is the system's foreign-function library);
//!   the design card's library names stay.
//! - No library file (a `src/` file of a crate, of `xtask` or of the Python
//!   extension, unit tests included) is over 800 lines: files are cut at
//!   their seams.
//! - Tests make their temporary folders with `tempfile` (removed when
//!   dropped, unique per test), not by hand under `std::env::temp_dir()`.
//! - No `use crate::` circle between the modules of a crate: the
//!   references through `crate::` paths (a name re-exported at the crate
//!   root counted as its module's) form no cycle, in any library crate.
//! - No library function is over 100 lines (its `fn` line to its closing
//!   brace), outside unit tests.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const PURE: [&str; 6] = ["wire", "polytope", "invariant", "dualqp", "mpc", "anytime"];
const FORBIDDEN: [&str; 9] = [
    "std::fs",
    "std::io::stdout",
    "std::io::stderr",
    "std::io::stdin",
    "println!",
    "eprintln!",
    "print!(",
    "eprint!(",
    "dbg!(",
];

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Every `.rs` file below `dir`; the unit-test files (`tests.rs`) only
/// with `tests`.
fn rust_files(dir: &Path, tests: bool, out: &mut Vec<PathBuf>) {
    let Ok(rd) = std::fs::read_dir(dir) else { return };
    for e in rd.flatten() {
        let p = e.path();
        if p.is_dir() {
            // Unit-test modules live in `src/<module>/tests.rs`: allowed to print.
            rust_files(&p, tests, out);
        } else if p.extension().is_some_and(|x| x == "rs")
            && (tests || p.file_name().is_some_and(|n| n != "tests.rs"))
        {
            out.push(p);
        }
    }
}

/// The code of `text` outside `#[cfg(test)]` modules and comments.
fn library_lines(text: &str) -> Vec<(usize, &str)> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim_start().starts_with("#[cfg(test)]") {
            break; // test modules close every library file in this workspace
        }
        let code = line.split("//").next().unwrap_or("");
        out.push((i + 1, code));
    }
    out
}

#[test]
fn lower_crates_do_no_io_and_print_nothing() {
    let mut found = Vec::new();
    let mut checked = 0;
    for krate in PURE {
        let src = workspace().join("crates").join(krate).join("src");
        assert!(src.is_dir(), "{} is missing", src.display());
        let mut files = Vec::new();
        rust_files(&src, false, &mut files);
        for f in files {
            let text = std::fs::read_to_string(&f).unwrap();
            checked += 1;
            for (n, code) in library_lines(&text) {
                for bad in FORBIDDEN {
                    if code.contains(bad) {
                        found.push(format!("{}:{n}: `{bad}`", f.display()));
                    }
                }
            }
        }
    }
    assert!(checked >= 30, "only {checked} files checked");
    assert!(found.is_empty(), "I/O or printing below `sim`:\n{}", found.join("\n"));
}

/// The longest a library file may be, in lines.
const MAX_FILE_LINES: usize = 800;

#[test]
fn no_library_file_is_over_800_lines() {
    let (mut checked, mut long) = (0, Vec::new());
    for dir in library_dirs() {
        let mut files = Vec::new();
        rust_files(&dir, true, &mut files);
        for f in files {
            let lines = std::fs::read_to_string(&f).unwrap().lines().count();
            checked += 1;
            if lines > MAX_FILE_LINES {
                long.push(format!("{}: {lines} lines", f.display()));
            }
        }
    }
    assert!(checked >= 100, "only {checked} files checked");
    assert!(long.is_empty(), "files over {MAX_FILE_LINES} lines:\n{}", long.join("\n"));
}

/// Unit tests live in `src/<module>/tests.rs` (declared `mod tests;`), so
/// a library file is its library code and nothing else.
#[test]
fn unit_tests_live_in_their_own_files() {
    let (mut checked, mut inline) = (0, Vec::new());
    for dir in library_dirs() {
        let mut files = Vec::new();
        rust_files(&dir, false, &mut files);
        for f in files {
            let text = std::fs::read_to_string(&f).unwrap();
            checked += 1;
            if text.lines().any(|l| l.trim_start().starts_with("mod tests {")) {
                inline.push(f.display().to_string());
            }
        }
    }
    assert!(checked >= 100, "only {checked} files checked");
    assert!(inline.is_empty(), "inline `mod tests {{ .. }}`:\n{}", inline.join("\n"));
}

#[test]
fn tests_make_temporary_folders_with_tempfile() {
    let root = workspace();
    let mut files = Vec::new();
    for dir in
        [root.join("crates"), root.join("tests"), root.join("xtask"), root.join("python/src")]
    {
        rust_files(&dir, true, &mut files);
    }
    let by_hand = ["std::env::temp_dir", "env::temp_dir()"];
    let this = Path::new(file!()).file_name().unwrap();
    let found: Vec<String> = files
        .iter()
        .filter(|f| f.file_name() != Some(this))
        .filter(|f| {
            let text = std::fs::read_to_string(f).unwrap();
            by_hand.iter().any(|b| text.contains(b))
        })
        .map(|f| f.display().to_string())
        .collect();
    assert!(files.len() >= 150, "only {} files checked", files.len());
    assert!(found.is_empty(), "temporary folders made by hand:\n{}", found.join("\n"));
}

#[test]
fn rust_version_covers_every_locked_dependency() {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = std::process::Command::new(cargo)
        .args(["metadata", "--format-version", "1", "--locked"])
        .current_dir(workspace())
        .output()
        .expect("run cargo metadata");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let parse = |v: &str| -> Vec<u64> {
        let mut p: Vec<u64> = v.split('.').map(|p| p.parse().unwrap_or(0)).collect();
        p.resize(3, 0);
        p
    };
    let mut ours: Option<Vec<u64>> = None;
    let mut highest: (Vec<u64>, String) = (vec![0], String::new());
    let members: Vec<&str> =
        meta["workspace_members"].as_array().unwrap().iter().filter_map(|m| m.as_str()).collect();
    for p in meta["packages"].as_array().unwrap() {
        let Some(rv) = p["rust_version"].as_str() else { continue };
        let v = parse(rv);
        if members.contains(&p["id"].as_str().unwrap_or("")) {
            ours = Some(v);
        } else if v > highest.0 {
            highest = (v, format!("{} {}", p["name"], p["version"]));
        }
    }
    let ours = ours.expect("the workspace declares a rust-version");
    assert!(
        ours >= highest.0,
        "rust-version {ours:?} is below {:?} needed by {}",
        highest.0,
        highest.1
    );
}

/// `(name, version)` of every package of a `Cargo.lock`.
fn locked_packages(path: &Path) -> Vec<(String, String)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut out = Vec::new();
    let mut name: Option<String> = None;
    for line in text.lines() {
        let value = |l: &str| l.split('"').nth(1).unwrap_or("").to_owned();
        if line == "[[package]]" {
            name = None;
        } else if line.starts_with("name = ") {
            name = Some(value(line));
        } else if line.starts_with("version = ")
            && let Some(n) = name.take()
        {
            out.push((n, value(line)));
        }
    }
    out
}

/// The Python extension's own lock (`python/Cargo.lock`) uses, for every
/// package the root lock also has, a version the root lock pins: the
/// binding runs the same code as the CLI and reuses its compiled
/// dependencies. Only pyo3's crates and the few they add are its own.
#[test]
fn python_lock_agrees_with_the_root_lock() {
    let root = locked_packages(&workspace().join("Cargo.lock"));
    let py = locked_packages(&workspace().join("python").join("Cargo.lock"));
    assert!(root.len() > 50 && py.len() > 50, "{} and {} packages", root.len(), py.len());
    let mut differ = Vec::new();
    let mut shared = 0;
    for (name, version) in &py {
        let root_versions: Vec<&str> =
            root.iter().filter(|(n, _)| n == name).map(|(_, v)| v.as_str()).collect();
        if root_versions.is_empty() {
            continue;
        }
        shared += 1;
        if !root_versions.contains(&version.as_str()) {
            differ.push(format!("{name} {version} (root: {})", root_versions.join(", ")));
        }
    }
    assert!(shared > 40, "only {shared} shared packages");
    assert!(differ.is_empty(), "python/Cargo.lock differs from Cargo.lock: {differ:?}");
    for own in ["anytime-rmpc-sim", "anytime-rmpc-anytime", "faer"] {
        assert!(py.iter().any(|(n, _)| n == own), "{own} missing from python/Cargo.lock");
    }
    assert!(py.iter().any(|(n, _)| n == "pyo3"));
    assert!(!root.iter().any(|(n, _)| n.starts_with("pyo3")), "pyo3 in the root lock");
}

/// `name version` → the feature lists `cargo tree` resolves it with (one per
/// build unit: a package built for the host and for the target, or with two
/// feature sets, shows up twice).
fn resolved_features(manifest: &Path, edges: &str) -> BTreeMap<String, BTreeSet<String>> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = std::process::Command::new(cargo)
        .args(["tree", "--locked", "--offline", "--prefix", "none", "-f", "{p} [{f}]"])
        .args(["-e", edges, "--target", "x86_64-unknown-linux-gnu", "--manifest-path"])
        .arg(manifest)
        .args(if manifest.ends_with("python/Cargo.toml") { &[][..] } else { &["--workspace"][..] })
        .current_dir(workspace())
        .output()
        .expect("run cargo tree");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let mut map: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        let Some((head, features)) = line.split_once(" [") else { continue };
        let mut words = head.split_whitespace();
        let (Some(name), Some(version)) = (words.next(), words.next()) else { continue };
        let features = features.trim_end_matches(" (*)").trim_end_matches(']');
        map.entry(format!("{name} {version}")).or_default().insert(features.to_owned());
    }
    map
}

/// The documentation build (no dev-dependencies) and the Python extension's
/// build resolve every package they share with the test build with the
/// features the test build has, so CI compiles each package once and not
/// three times: `tests/Cargo.toml` and `python/Cargo.toml` name the union
/// (see the comments there). A new dependency that turns on a feature in
/// one build only fails here, naming the package and both feature lists.
#[test]
fn the_three_builds_share_their_compiled_packages() {
    let root = workspace().join("Cargo.toml");
    let test = resolved_features(&root, "normal,build,dev");
    let doc = resolved_features(&root, "normal,build");
    let python = resolved_features(&workspace().join("python").join("Cargo.toml"), "normal,build");
    assert!(test.len() > 100 && python.len() > 100, "{} and {}", test.len(), python.len());
    let mut differ = Vec::new();
    for (build, graph) in [("cargo doc", &doc), ("python", &python)] {
        for (package, variants) in graph {
            let Some(in_test) = test.get(package) else { continue };
            if !variants.is_subset(in_test) {
                differ.push(format!("{build}: {package} {variants:?}, test build {in_test:?}"));
            }
        }
    }
    assert!(differ.is_empty(), "features differ from the test build's: {differ:#?}");
    // A dev-dependency that builds syn for the target (cbindgen) makes the
    // test build share the host's proc-macro2 with the target's, which the
    // documentation build (no dev-dependencies) cannot: it would recompile
    // every derive macro and the crates above them. cbindgen is therefore a
    // normal dependency of `testkit`, a documented library.
    let manifest = std::fs::read_to_string(workspace().join("crates/testkit/Cargo.toml")).unwrap();
    let dependencies = manifest.split("[dependencies]").nth(1).unwrap_or("");
    assert!(dependencies.contains("\ncbindgen.workspace = true"), "cbindgen left testkit");
    for member in ["crates/ffi", "tests", "crates/cli", "crates/sim"] {
        let m = std::fs::read_to_string(workspace().join(member).join("Cargo.toml")).unwrap();
        let dev =
            m.split("[dev-dependencies]").nth(1).unwrap_or("").split("\n[").next().unwrap_or("");
        assert!(!dev.contains("cbindgen"), "{member} has cbindgen as a dev-dependency");
    }
}

/// No crate built for this platform links a native library: the only
/// `links` key allowed is rayon-core's, which it uses to forbid two copies
/// of itself in one build (it links nothing). freetype and fontconfig (through
/// plotters' `ttf` feature) would show up here.
#[test]
fn no_crate_links_a_c_library() {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let target = "x86_64-unknown-linux-gnu";
    let out = std::process::Command::new(cargo)
        .args([
            "metadata",
            "--format-version",
            "1",
            "--locked",
            "--offline",
            "--filter-platform",
            target,
        ])
        .current_dir(workspace())
        .output()
        .expect("run cargo metadata");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let built: Vec<&str> = meta["resolve"]["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|n| n["id"].as_str())
        .collect();
    assert!(built.len() > 50, "only {} packages resolved", built.len());
    let linking: Vec<String> = meta["packages"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|p| built.contains(&p["id"].as_str().unwrap_or("")))
        .filter_map(|p| p["links"].as_str().map(|l| format!("{} (links {l})", p["name"])))
        .filter(|s| !s.starts_with("\"rayon-core\""))
        .collect();
    assert!(linking.is_empty(), "crates that link native libraries: {linking:?}");
}

/// The one library not named by its crate's stem: the C ABI's package
/// `anytime-rmpc-ffi` (folder `crates/ffi`) builds `libanytime_rmpc.a` and
/// `libanytime_rmpc.so`, since the stem would make `libffi`, the name of
/// the system's foreign-function library, which C programs also link.
const LIBRARY_NAME_EXCEPTION: (&str, &str) = ("anytime-rmpc-ffi", "anytime_rmpc");

/// The target kinds of a library (`cargo metadata` lists a library with
/// `crate-type = ["cdylib", "staticlib", "rlib"]` by those kinds, not `lib`).
const LIBRARY_KINDS: [&str; 6] = ["lib", "rlib", "dylib", "cdylib", "staticlib", "proc-macro"];

/// Every workspace member has one name stem: its folder, its package name
/// (published crates carry the `anytime-rmpc-` prefix, internal ones none)
/// and its library name (if it has one) agree, except the library of
/// [`LIBRARY_NAME_EXCEPTION`], which must be named as it says (and exist).
/// The Python extension is not a member (its library must be `_core`, the
/// module maturin builds).
#[test]
fn every_crate_has_one_name_stem() {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = std::process::Command::new(cargo)
        .args(["metadata", "--format-version", "1", "--locked", "--no-deps", "--offline"])
        .current_dir(workspace())
        .output()
        .expect("run cargo metadata");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let mut bad = Vec::new();
    let mut stems = Vec::new();
    let mut exception_found = false;
    for p in meta["packages"].as_array().unwrap() {
        let name = p["name"].as_str().unwrap();
        let manifest = Path::new(p["manifest_path"].as_str().unwrap());
        let folder = manifest.parent().and_then(|d| d.file_name()).unwrap().to_string_lossy();
        let published = p["publish"].as_array().is_none_or(|r| !r.is_empty());
        let stem = match name.strip_prefix("anytime-rmpc-") {
            Some(s) => s,
            None if !published || name == "dualqp" => name,
            None => {
                bad.push(format!("{name}: a published crate without the `anytime-rmpc-` prefix"));
                name
            }
        };
        if folder != stem {
            bad.push(format!("{name}: folder `{folder}`, stem `{stem}`"));
        }
        for t in p["targets"].as_array().unwrap() {
            let kinds = t["kind"].as_array().unwrap();
            if !kinds.iter().any(|k| LIBRARY_KINDS.iter().any(|l| k == l)) {
                continue;
            }
            let want = if name == LIBRARY_NAME_EXCEPTION.0 {
                exception_found = true;
                LIBRARY_NAME_EXCEPTION.1.to_owned()
            } else {
                stem.replace('-', "_")
            };
            if t["name"].as_str() != Some(&want) {
                bad.push(format!("{name}: library `{}`, expected `{want}`", t["name"]));
            }
        }
        stems.push(stem.to_owned());
    }
    assert!(bad.is_empty(), "crates whose names disagree:\n{}", bad.join("\n"));
    assert!(
        exception_found,
        "the name exception {LIBRARY_NAME_EXCEPTION:?} matches no library: remove it"
    );
    for lib in ["polytope", "invariant", "mpc", "anytime", "sim", "campaign", "cli", "ffi", "tests"]
    {
        assert!(stems.iter().any(|s| s == lib), "no crate `{lib}` in {stems:?}");
    }
}

// ---------------------------------------------------------------------------
// Structure: no module circles, no long functions.

/// `text` with its comments removed and the contents of its string and
/// character literals blanked (the quotes stay, line breaks stay), cut at
/// the first `#[cfg(test)]`: the code the structure checks read.
fn code_of(text: &str) -> String {
    let c: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < c.len() {
        let next = c.get(i + 1).copied();
        match c[i] {
            '/' if next == Some('/') => {
                while i < c.len() && c[i] != '\n' {
                    i += 1;
                }
            }
            '/' if next == Some('*') => {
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
                        if c[i] == '\n' {
                            out.push('\n');
                        }
                        i += 1;
                    }
                }
            }
            'r' if (next == Some('"') || next == Some('#'))
                && !c.get(i.wrapping_sub(1)).is_some_and(|p| p.is_alphanumeric() || *p == '_') =>
            {
                // A raw string r#…"…"#…: skip to the quote and as many hashes.
                let mut j = i + 1;
                while c.get(j) == Some(&'#') {
                    j += 1;
                }
                if c.get(j) != Some(&'"') {
                    out.push('r');
                    i += 1;
                    continue;
                }
                let hashes = j - i - 1;
                j += 1;
                while j < c.len() {
                    if c[j] == '"' && (0..hashes).all(|h| c.get(j + 1 + h) == Some(&'#')) {
                        j += 1 + hashes;
                        break;
                    }
                    if c[j] == '\n' {
                        out.push('\n');
                    }
                    j += 1;
                }
                out.push_str("\"\"");
                i = j;
            }
            '"' => {
                i += 1;
                while i < c.len() && c[i] != '"' {
                    if c[i] == '\\' {
                        i += 1;
                    }
                    if c.get(i) == Some(&'\n') {
                        out.push('\n');
                    }
                    i += 1;
                }
                out.push_str("\"\"");
                i += 1;
            }
            '\'' => {
                // A character literal ('x', '\n', '\u{..}') or a lifetime.
                let close = if next == Some('\\') {
                    (i + 2..c.len().min(i + 12)).find(|&j| c[j] == '\'')
                } else if c.get(i + 2) == Some(&'\'') {
                    Some(i + 2)
                } else {
                    None
                };
                match close {
                    Some(j) => {
                        out.push_str("''");
                        i = j + 1;
                    }
                    None => {
                        out.push('\'');
                        i += 1;
                    }
                }
            }
            ch => {
                out.push(ch);
                i += 1;
            }
        }
    }
    match out.find("#[cfg(test)]") {
        Some(k) => out[..k].to_string(),
        None => out,
    }
}

/// The library source folders the structure checks read: every crate's
/// `src/`, `xtask/src` and the Python extension's `src/`.
fn library_dirs() -> Vec<PathBuf> {
    let root = workspace();
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(root.join("crates"))
        .unwrap()
        .flatten()
        .map(|e| e.path().join("src"))
        .filter(|p| p.is_dir())
        .collect();
    dirs.sort();
    dirs.extend([root.join("xtask/src"), root.join("python/src")]);
    dirs
}

/// The modules of the crate whose sources are in `src`, by path
/// (`""` for the crate root, `"terminal::method"` for
/// `src/terminal/method.rs`), each with its code ([`code_of`]). Unit-test
/// files, `src/bin/` and a binary's `main.rs` beside a `lib.rs` are left
/// out.
fn crate_modules(src: &Path) -> std::collections::BTreeMap<String, String> {
    let mut files = Vec::new();
    rust_files(src, false, &mut files);
    let has_lib = src.join("lib.rs").is_file();
    let mut out = std::collections::BTreeMap::new();
    for f in files {
        let rel = f.strip_prefix(src).unwrap();
        let mut parts: Vec<String> =
            rel.with_extension("").iter().map(|s| s.to_string_lossy().into_owned()).collect();
        if parts.first().is_some_and(|p| p == "bin") || (has_lib && parts == ["main"]) {
            continue;
        }
        if parts.last().is_some_and(|p| p == "lib" || p == "main" || p == "mod") {
            parts.pop();
        }
        out.insert(parts.join("::"), code_of(&std::fs::read_to_string(&f).unwrap()));
    }
    out
}

/// The paths named by the use tree (or path expression) at the start of
/// `s`: `a::{b, c::D as E}` gives `[a, b]` and `[a, c, D]`.
fn use_paths(s: &str) -> Vec<Vec<String>> {
    fn token(s: &[char], i: &mut usize) -> Option<String> {
        while *i < s.len() && s[*i].is_whitespace() {
            *i += 1;
        }
        let start = *i;
        if start >= s.len() {
            return None;
        }
        if s[start].is_alphanumeric() || s[start] == '_' {
            while *i < s.len() && (s[*i].is_alphanumeric() || s[*i] == '_') {
                *i += 1;
            }
        } else if s[start] == ':' && s.get(start + 1) == Some(&':') {
            *i += 2;
        } else {
            *i += 1;
        }
        Some(s[start..*i].iter().collect())
    }
    fn peek(s: &[char], i: usize) -> Option<String> {
        let mut j = i;
        token(s, &mut j)
    }
    fn tree(s: &[char], i: &mut usize, prefix: &[String], out: &mut Vec<Vec<String>>) {
        let mut path = prefix.to_vec();
        loop {
            match token(s, i).as_deref() {
                Some("{") => loop {
                    if peek(s, *i).as_deref() == Some("}") {
                        token(s, i);
                        return;
                    }
                    tree(s, i, &path, out);
                    match token(s, i).as_deref() {
                        Some(",") => {}
                        _ => return,
                    }
                },
                Some("*") => {
                    out.push(path);
                    return;
                }
                Some(t) if t.chars().all(|c| c.is_alphanumeric() || c == '_') => {
                    if t != "self" {
                        path.push(t.to_string());
                    }
                    if peek(s, *i).as_deref() == Some("::") {
                        token(s, i);
                        continue;
                    }
                    if peek(s, *i).as_deref() == Some("as") {
                        token(s, i);
                        token(s, i);
                    }
                    out.push(path);
                    return;
                }
                _ => {
                    out.push(path);
                    return;
                }
            }
        }
    }
    let chars: Vec<char> = s.chars().take(2000).collect();
    let mut out = Vec::new();
    tree(&chars, &mut 0, &[], &mut out);
    out
}

/// The module-to-module references of one crate through `crate::` paths
/// (in `use` items and in code), a name re-exported at the crate root
/// resolved to the module it comes from.
fn crate_graph(
    src: &Path,
) -> std::collections::BTreeMap<String, std::collections::BTreeSet<String>> {
    use std::collections::{BTreeMap, BTreeSet};
    let modules = crate_modules(src);
    // Names re-exported by the crate root: `pub use a::b::{C, D};`.
    let mut reexported: BTreeMap<String, Vec<String>> = BTreeMap::new();
    if let Some(root) = modules.get("") {
        for (k, _) in root.match_indices("pub use ") {
            for mut path in use_paths(&root[k + "pub use ".len()..]) {
                if let Some(name) = path.pop() {
                    reexported.insert(name, path);
                }
            }
        }
    }
    let resolve = |segs: &[String]| -> Option<String> {
        let mut segs = segs.to_vec();
        for _ in 0..4 {
            for k in (1..=segs.len()).rev() {
                let cand = segs[..k].join("::");
                if modules.contains_key(&cand) {
                    return Some(cand);
                }
            }
            let via = reexported.get(segs.first()?)?;
            segs = via.iter().cloned().chain(segs[1..].iter().cloned()).collect();
        }
        None
    };
    let mut graph = BTreeMap::new();
    for (m, code) in &modules {
        let mut to = BTreeSet::new();
        for (k, _) in code.match_indices("crate::") {
            let before = code[..k].chars().next_back();
            if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == '$') {
                continue;
            }
            for path in use_paths(&code[k + "crate::".len()..]) {
                if let Some(t) = resolve(&path)
                    && t != *m
                    && !t.is_empty()
                {
                    to.insert(t);
                }
            }
        }
        graph.insert(m.clone(), to);
    }
    graph
}

/// The strongly connected components of `graph` with more than one module
/// (Tarjan's algorithm): its circles.
fn circles(
    graph: &std::collections::BTreeMap<String, std::collections::BTreeSet<String>>,
) -> Vec<Vec<String>> {
    use std::collections::BTreeMap;
    struct State<'g> {
        graph: &'g BTreeMap<String, std::collections::BTreeSet<String>>,
        index: BTreeMap<&'g str, usize>,
        low: BTreeMap<&'g str, usize>,
        stack: Vec<&'g str>,
        out: Vec<Vec<String>>,
    }
    fn visit<'g>(s: &mut State<'g>, v: &'g str) {
        let n = s.index.len();
        s.index.insert(v, n);
        s.low.insert(v, n);
        s.stack.push(v);
        for w in &s.graph[v] {
            let w = w.as_str();
            if !s.index.contains_key(w) {
                visit(s, w);
                let lw = s.low[w];
                let lv = s.low.get_mut(v).unwrap();
                *lv = (*lv).min(lw);
            } else if s.stack.contains(&w) {
                let iw = s.index[w];
                let lv = s.low.get_mut(v).unwrap();
                *lv = (*lv).min(iw);
            }
        }
        if s.low[v] == s.index[v] {
            let mut comp = Vec::new();
            while let Some(w) = s.stack.pop() {
                comp.push(w.to_string());
                if w == v {
                    break;
                }
            }
            if comp.len() > 1 {
                comp.sort();
                s.out.push(comp);
            }
        }
    }
    let mut s = State {
        graph,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        out: Vec::new(),
    };
    for v in graph.keys() {
        if !s.index.contains_key(v.as_str()) {
            visit(&mut s, v);
        }
    }
    s.out
}

/// The reader of the module graph finds the circles it is shown.
#[test]
fn the_module_graph_reader_sees_circles() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path();
    std::fs::create_dir_all(src.join("a")).unwrap();
    let files = [
        ("lib.rs", "mod a; mod b; mod c; pub use c::{Thing, other::Other as O};"),
        ("a.rs", "use crate::{b::B, Thing}; // crate::d is a comment\nmod inner;"),
        ("a/inner.rs", "fn f() { let s = \"crate::b\"; }"),
        ("b.rs", "pub struct B; fn g() -> crate::a::A { todo!() }"),
        ("c.rs", "pub struct Thing;\n#[cfg(test)]\nmod tests { use crate::a::A; }"),
    ];
    for (name, text) in files {
        std::fs::write(src.join(name), text).unwrap();
    }
    let g = crate_graph(src);
    assert_eq!(g["a"].iter().collect::<Vec<_>>(), ["b", "c"], "{g:?}");
    assert!(g["a::inner"].is_empty() && g["c"].is_empty(), "{g:?}");
    assert_eq!(circles(&g), [vec!["a".to_string(), "b".to_string()]]);
}

#[test]
fn no_module_circle_in_any_crate() {
    let mut found = Vec::new();
    let mut modules = 0;
    for dir in library_dirs() {
        let g = crate_graph(&dir);
        modules += g.len();
        for c in circles(&g) {
            let at = dir.strip_prefix(workspace()).unwrap_or(&dir);
            found.push(format!("{}: {}", at.display(), c.join(" ↔ ")));
        }
    }
    assert!(modules >= 100, "only {modules} modules read");
    assert!(found.is_empty(), "`use crate::` circles between modules:\n{}", found.join("\n"));
}

/// The longest a library function may be, in lines (its `fn` line to its
/// closing brace).
const MAX_FN_LINES: usize = 100;

/// The functions of `code` ([`code_of`]) with a body: name, first line
/// (1-based) and length in lines.
fn functions(code: &str) -> Vec<(String, usize, usize)> {
    let lines: Vec<&str> = code.lines().collect();
    let mut out = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        let mut rest = *line;
        while let Some(k) = rest.find("fn ") {
            let before = rest[..k].chars().next_back();
            let after = rest[k + 3..].trim_start();
            let name: String =
                after.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
            rest = &rest[k + 3..];
            if before.is_some_and(|c| c.is_alphanumeric() || c == '_') || name.is_empty() {
                continue;
            }
            // Find the body: the first `{` before any `;`, then its match.
            let (mut depth, mut started) = (0i64, false);
            let mut end = None;
            'scan: for (j, l) in lines.iter().enumerate().skip(i) {
                let text = if j == i { &line[line.find("fn ").unwrap_or(0)..] } else { l };
                for ch in text.chars() {
                    match ch {
                        ';' if !started => break 'scan,
                        '{' => {
                            depth += 1;
                            started = true;
                        }
                        '}' => depth -= 1,
                        _ => {}
                    }
                    if started && depth == 0 {
                        end = Some(j);
                        break 'scan;
                    }
                }
            }
            if let Some(j) = end {
                out.push((name, i + 1, j - i + 1));
            }
            break;
        }
    }
    out
}

#[test]
fn the_function_reader_measures_bodies() {
    let code = code_of(
        "fn a() {\n    let s = \"}\";\n    let c = '{';\n}\ntrait T { fn b(&self); }\n\
         impl X {\n    pub(crate) fn c<'a>(x: &'a u8)\n    where u8: Copy,\n    {\n        \
         let f = |v: fn(u8) -> u8| v;\n    }\n}\n#[cfg(test)]\nfn d() {}\n",
    );
    let f = functions(&code);
    assert_eq!(f, [("a".to_string(), 1, 4), ("c".to_string(), 7, 5)], "{code}");
}

#[test]
fn no_library_function_is_over_100_lines() {
    let (mut checked, mut long) = (0, Vec::new());
    for dir in library_dirs() {
        let mut files = Vec::new();
        rust_files(&dir, false, &mut files);
        for f in files {
            for (name, line, n) in functions(&code_of(&std::fs::read_to_string(&f).unwrap())) {
                checked += 1;
                if n > MAX_FN_LINES {
                    let at = f.strip_prefix(workspace()).unwrap_or(&f);
                    long.push(format!("{}:{line}: `{name}` is {n} lines", at.display()));
                }
            }
        }
    }
    assert!(checked >= 1000, "only {checked} functions measured");
    assert!(long.is_empty(), "functions over {MAX_FN_LINES} lines:\n{}", long.join("\n"));
}

/// Every library file with its code ([`code_of`]), by path relative to the
/// workspace.
fn library_code() -> Vec<(String, String)> {
    let mut out = Vec::new();
    for dir in library_dirs() {
        let mut files = Vec::new();
        rust_files(&dir, false, &mut files);
        for f in files {
            let at = f.strip_prefix(workspace()).unwrap_or(&f).display().to_string();
            out.push((at, code_of(&std::fs::read_to_string(&f).unwrap())));
        }
    }
    out.sort();
    out
}

/// The places where `needle` occurs as a whole word in library code.
fn occurrences(code: &[(String, String)], needle: &str) -> Vec<String> {
    let word = |c: Option<char>| c.is_some_and(|c| c.is_alphanumeric() || c == '_');
    let mut out = Vec::new();
    for (path, text) in code {
        for (k, _) in text.match_indices(needle) {
            let (before, after) =
                (text[..k].chars().next_back(), text[k + needle.len()..].chars().next());
            let starts_word = word(needle.chars().next());
            let ends_word = word(needle.chars().next_back());
            let inside_a_word = starts_word && word(before) || ends_word && word(after);
            if !inside_a_word {
                out.push(path.clone());
            }
        }
    }
    out
}

#[test]
fn one_definition_of_each_idea() {
    let code = library_code();
    let mut twice = Vec::new();
    // (what, the text of its definition): defined once in the workspace.
    for (what, needle) in [
        ("the parallelism of independent work", "enum Parallelism"),
        ("the LP engine", "enum LpEngine"),
        ("the error-chain formatter (anytime::error_chain)", ".source"),
        ("the fingerprint scheme (wire::Fingerprint)", "struct Fingerprint"),
        ("the fingerprint's hash (wire::Fingerprint)", "Sha256::new"),
        ("the wire form of f64 arrays (wire::f64s)", "f64::from_le_bytes"),
    ] {
        let mut at = occurrences(&code, needle);
        at.dedup(); // one file may use it twice (the error chain's loop)
        if at.len() != 1 {
            twice.push(format!("{what} (`{needle}`) in {} files: {at:?}", at.len()));
        }
    }
    // One `dot` per crate: polytope's sums left to right (the LP
    // certificates' arithmetic), dualqp's in four lanes (the QP kernels');
    // they round differently, so they are two kernels, each written once.
    let dots = occurrences(&code, "fn dot");
    let mut crates: Vec<&str> = dots.iter().map(|p| p.split("/src/").next().unwrap_or(p)).collect();
    crates.sort();
    if crates.windows(2).any(|w| w[0] == w[1]) {
        twice.push(format!("`fn dot` twice in a crate: {dots:?}"));
    }
    // One PRNG family: seeded ChaCha8 streams (rand_chacha), no generator
    // written by hand.
    for needle in [
        "splitmix64",
        "SplitMix",
        "xorshift",
        "Xorshift",
        "0xBF58_476D_1CE4_E5B9", // SplitMix64's first multiplier
        "0x2545_F491_4F6C_DD1D", // xorshift*'s multiplier
        "^= state << 13",        // a xorshift step
    ] {
        let at = occurrences(&code, needle);
        if !at.is_empty() {
            twice.push(format!("a hand-written generator (`{needle}`) in {at:?}"));
        }
    }
    assert!(code.len() >= 100, "only {} files read", code.len());
    assert!(twice.is_empty(), "ideas defined more than once:\n{}", twice.join("\n"));
}

/// One run path: the closed loop (`sim::closed_loop::run_closed_loop*`) is
/// called in library code by `Experiment::run` only (`sim/src/experiment`),
/// so every front (CLI, campaign, Python, xtask) goes through it; a front
/// that looped over controllers itself would show here.
#[test]
fn every_front_runs_through_experiment_run() {
    let code = library_code();
    let mut callers: Vec<String> = ["run_closed_loop(", "run_closed_loop_with("]
        .iter()
        .flat_map(|needle| occurrences(&code, needle))
        .filter(|p| !p.ends_with("sim/src/closed_loop.rs"))
        .collect();
    callers.sort();
    callers.dedup();
    assert_eq!(
        callers,
        ["crates/sim/src/experiment/mod.rs"],
        "closed loops run outside Experiment::run"
    );
}
