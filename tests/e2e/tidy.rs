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

use std::path::{Path, PathBuf};

const PURE: [&str; 5] = ["polytope", "invariant", "dualqp", "mpc", "anytime"];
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
    let root = workspace();
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(root.join("crates"))
        .unwrap()
        .flatten()
        .map(|e| e.path().join("src"))
        .filter(|p| p.is_dir())
        .collect();
    dirs.extend([root.join("xtask/src"), root.join("python/src")]);
    let (mut checked, mut long) = (0, Vec::new());
    for dir in dirs {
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
