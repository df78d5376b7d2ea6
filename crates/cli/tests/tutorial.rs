//! Runs `docs/tutorial.md` and `docs/modelling.md`, so that neither can go
//! stale.
//!
//! A page's fenced code blocks are taken in document order, in one
//! fresh temporary working directory:
//!
//! - a block whose info string carries `file=PATH` (`toml file=quadrotor.toml`,
//!   `c file=loop.c`, `cpp file=…`, `text file=expected/sets.txt`, any
//!   language) is written to `PATH`, relative to the working directory
//!   (parent folders are created; an absolute path or `..` is refused), and
//!   the blocks after it see the file;
//! - a block whose info string is `sh` is run with `bash -euo pipefail -c`
//!   in the working directory, and must exit 0. Each block is its own shell:
//!   variables and `cd` do not carry over (files do). Checks of the output
//!   are written in the blocks themselves, with grep, awk, test, diff — no
//!   Python;
//! - any other block (`text`, `json`, … without `file=`) is illustrative and
//!   not run. A block without an info string, or with a shell-like one other
//!   than `sh` (`bash`, `shell`, `console`, `zsh`), is an error: it would look
//!   like a command that the test silently skips.
//!
//! The environment of an `sh` block is the test's, plus:
//!
//! - `PATH`: the folder of the `rmpc` binary under test first;
//! - `RMPC_REPO`: the repository's root (for headers, sources, examples);
//! - `RMPC_LIB_DIR`: the folder holding `libanytime_rmpc.a` of the same
//!   build (`target/<profile>/deps/` under `cargo test`, else the binary's);
//! - `CC`: the C compiler, the test's `CC` if set, else `cc`;
//! - `LC_ALL=C`, so that sort, awk and grep behave the same everywhere.
//!
//! On failure the test reports the block's line in the page, its
//! text, its exit status, stdout and stderr. With `RMPC_TUTORIAL_KEEP=1` the
//! working directory is kept and its path printed.
//!
//! Section 6 compiles a C program against `libanytime_rmpc.a`
//! (`RMPC_LIB_DIR`): `cargo test --workspace` builds it with every other
//! target; running this test alone needs
//! `cargo build --profile ci-test -p anytime-rmpc-ffi` first.
//!
//! A second test checks that the tutorial still has an `sh` block for every
//! step it teaches ([`REQUIRED`]), so deleting a section fails too.

use std::path::{Component, Path, PathBuf};
use std::process::{Command, Stdio};

/// Commands that some `sh` block of the tutorial must run, with the step
/// they stand for.
const REQUIRED: &[(&str, &str)] = &[
    ("rmpc scenario check", "2. check the scenario file"),
    ("rmpc sets", "3. read the offline sets"),
    ("rmpc simulate", "4. run the closed loop"),
    ("rmpc campaign", "5. choose α with a campaign"),
    ("rmpc build", "6. write the tables artifact"),
    ("./quad_loop quadrotor.rmpc", "6. run the C loop on it"),
];

/// Info strings that look like commands but are not `sh`.
const SHELL_LIKE: &[&str] = &["bash", "shell", "console", "zsh", "shell-session", "sh-session"];

/// One fenced code block.
#[derive(Debug, Clone, PartialEq)]
struct Block {
    /// 1-based line of the opening fence.
    line: usize,
    /// The info string, trimmed.
    info: String,
    /// The content, with a final newline after every line.
    text: String,
}

/// What the harness does with a block.
#[derive(Debug, Clone, PartialEq)]
enum Kind {
    /// Run it with bash.
    Run,
    /// Write it to this relative path.
    Write(PathBuf),
    /// Show only.
    Illustrative,
}

/// The fenced code blocks of a CommonMark document (backtick or tilde
/// fences of at least three characters, indented by at most three spaces;
/// a block closes at a fence of the same character at least as long).
fn parse(md: &str) -> Result<Vec<Block>, String> {
    struct Open {
        line: usize,
        ch: char,
        len: usize,
        indent: usize,
        info: String,
        text: String,
    }
    let mut blocks = Vec::new();
    let mut open: Option<Open> = None;
    for (i, raw) in md.lines().enumerate() {
        let indent = raw.len() - raw.trim_start_matches(' ').len();
        let rest = &raw[indent..];
        let fence = |ch: char| rest.chars().take_while(|&c| c == ch).count();
        match &mut open {
            None => {
                if indent > 3 {
                    continue;
                }
                for ch in ['`', '~'] {
                    let len = fence(ch);
                    if len >= 3 {
                        let info = rest[len..].trim().to_owned();
                        if ch == '`' && info.contains('`') {
                            break; // an inline code span, not a fence
                        }
                        open =
                            Some(Open { line: i + 1, ch, len, indent, info, text: String::new() });
                        break;
                    }
                }
            }
            Some(o) => {
                let len = fence(o.ch);
                if indent <= 3 && len >= o.len && rest[len..].trim().is_empty() {
                    let o = open.take().expect("an open block");
                    blocks.push(Block { line: o.line, info: o.info, text: o.text });
                } else {
                    // Content lines lose up to the opening fence's indentation.
                    let strip = indent.min(o.indent);
                    o.text.push_str(&raw[strip..]);
                    o.text.push('\n');
                }
            }
        }
    }
    match open {
        Some(o) => Err(format!("line {}: the code block `{}` is never closed", o.line, o.info)),
        None => Ok(blocks),
    }
}

/// What to do with a block, from its info string.
fn kind(b: &Block) -> Result<Kind, String> {
    let mut words = b.info.split_whitespace();
    let lang = words.next().unwrap_or("");
    let mut file = None;
    for w in words {
        match w.split_once('=') {
            Some(("file", p)) if !p.is_empty() => {
                let p = PathBuf::from(p);
                let safe = p.components().all(|c| matches!(c, Component::Normal(_)));
                if !safe {
                    return Err(format!(
                        "line {}: `file={}` must be a relative path without `..`",
                        b.line,
                        p.display()
                    ));
                }
                file = Some(p);
            }
            _ => {
                return Err(format!(
                    "line {}: unknown attribute `{w}` in the info string `{}` (only `file=PATH`)",
                    b.line, b.info
                ));
            }
        }
    }
    if let Some(p) = file {
        return Ok(Kind::Write(p));
    }
    if lang == "sh" {
        return Ok(Kind::Run);
    }
    if lang.is_empty() || SHELL_LIKE.contains(&lang) {
        return Err(format!(
            "line {}: a code block with the info string `{}`: use `sh` for a command the test runs, \
             `text` for output that it does not",
            b.line, b.info
        ));
    }
    Ok(Kind::Illustrative)
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().expect("the repository root")
}

/// The blocks of `docs/<page>`, with what the harness does with each.
fn page(name: &str) -> (PathBuf, Vec<(Block, Kind)>) {
    let path = repo().join("docs").join(name);
    let md = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    let blocks = parse(&md).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let kinds = blocks
        .into_iter()
        .map(|b| {
            let k = kind(&b).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            (b, k)
        })
        .collect();
    (path, kinds)
}

/// The environment of an `sh` block.
fn block_env() -> Vec<(&'static str, String)> {
    let bin = Path::new(env!("CARGO_BIN_EXE_rmpc"));
    let bin_dir = bin.parent().expect("the binary's folder");
    let mut paths = vec![bin_dir.to_path_buf()];
    if let Some(p) = std::env::var_os("PATH") {
        paths.extend(std::env::split_paths(&p));
    }
    let path = std::env::join_paths(paths).expect("a PATH");
    // `cargo test` leaves the C ABI's static library in `deps/` (it copies
    // it next to the binaries only for `cargo build`): prefer that one, from
    // the same build as the binary.
    let lib_dir = [bin_dir.join("deps"), bin_dir.to_path_buf()]
        .into_iter()
        .find(|d| d.join("libanytime_rmpc.a").is_file())
        .unwrap_or_else(|| bin_dir.to_path_buf());
    vec![
        ("PATH", path.to_string_lossy().into_owned()),
        ("RMPC_LIB_DIR", lib_dir.to_string_lossy().into_owned()),
        ("RMPC_REPO", repo().to_string_lossy().into_owned()),
        ("CC", std::env::var("CC").unwrap_or_else(|_| "cc".to_owned())),
        ("LC_ALL", "C".to_owned()),
    ]
}

fn tutorial() -> (PathBuf, Vec<(Block, Kind)>) {
    page("tutorial.md")
}

#[test]
fn tutorial_runs() {
    run_page(tutorial());
}

/// Every feature the modelling page documents, by a key or a command that
/// some block must contain, with its section.
const MODELLING: &[(&str, &str)] = &[
    ("states = [", "1. names"),
    ("state_units = [", "1. units"),
    ("eps = [", "2. an error bound per state"),
    ("rate = [[", "3. a rate cost"),
    ("[constraints.rate]", "3. rate limits"),
    ("[constraints.output]", "4. outputs"),
    ("kind = \"discrete\"", "5. a discrete-time plant"),
    ("[setpoint]", "6. a set-point"),
    ("rmpc simulate", "7. reading the results"),
];

#[test]
fn modelling_page_runs() {
    let (path, blocks) = page("modelling.md");
    let missing: Vec<String> = MODELLING
        .iter()
        .filter(|(key, _)| {
            !blocks.iter().any(|(b, k)| *k != Kind::Illustrative && b.text.contains(key))
        })
        .map(|(key, what)| format!("`{key}` ({what})"))
        .collect();
    assert!(missing.is_empty(), "{}: no block shows {}", path.display(), missing.join(", "));
    run_page((path, blocks));
}

/// Runs the blocks of a page in document order in one fresh folder.
fn run_page((path, blocks): (PathBuf, Vec<(Block, Kind)>)) {
    let dir =
        tempfile::Builder::new().prefix("rmpc-tutorial-").tempdir().expect("a temporary folder");
    let keep = std::env::var_os("RMPC_TUTORIAL_KEEP").is_some();
    let env = block_env();
    let mut ran = 0;
    for (b, k) in &blocks {
        match k {
            Kind::Illustrative => {}
            Kind::Write(p) => {
                let target = dir.path().join(p);
                if let Some(parent) = target.parent() {
                    std::fs::create_dir_all(parent).expect("create the file's folder");
                }
                std::fs::write(&target, &b.text)
                    .unwrap_or_else(|e| panic!("writing {}: {e}", target.display()));
            }
            Kind::Run => {
                let out = Command::new("bash")
                    .args(["-euo", "pipefail", "-c", &b.text])
                    .current_dir(dir.path())
                    .envs(env.iter().map(|(k, v)| (*k, v.as_str())))
                    .stdin(Stdio::null())
                    .output()
                    .expect("run bash");
                ran += 1;
                if !out.status.success() {
                    let kept = if keep {
                        let p = dir.keep();
                        format!("\nworking directory kept: {}", p.display())
                    } else {
                        "\n(set RMPC_TUTORIAL_KEEP=1 to keep the working directory)".to_owned()
                    };
                    panic!(
                        "{}:{}: the sh block failed ({})\n--- block ---\n{}--- stdout ---\n{}\n--- stderr ---\n{}{kept}",
                        path.display(),
                        b.line,
                        out.status,
                        b.text,
                        String::from_utf8_lossy(&out.stdout),
                        String::from_utf8_lossy(&out.stderr),
                    );
                }
            }
        }
    }
    assert!(ran > 0, "{}: no sh block ran", path.display());
    if keep {
        println!("working directory kept: {}", dir.keep().display());
    }
}

#[test]
fn tutorial_has_every_step() {
    let (path, blocks) = tutorial();
    let sh: Vec<&Block> = blocks.iter().filter(|(_, k)| *k == Kind::Run).map(|(b, _)| b).collect();
    let missing: Vec<String> = REQUIRED
        .iter()
        .filter(|(cmd, _)| !sh.iter().any(|b| b.text.contains(cmd)))
        .map(|(cmd, step)| format!("`{cmd}` (step {step})"))
        .collect();
    assert!(missing.is_empty(), "{}: no sh block runs {}", path.display(), missing.join(", "));
    for b in &sh {
        assert!(
            !b.text.contains("python"),
            "{}:{}: an sh block uses Python; the test must not need it (use grep, awk, test)",
            path.display(),
            b.line
        );
    }
}

#[test]
fn fences_are_parsed_with_their_lines() {
    let md = "# t\n\n```sh\necho 1\n```\n\ntext `inline` and ```not a fence```\n\n  ~~~~ toml file=a/b.toml\n  x = 1\n  ```\n  ~~~~\n\n````text\n```sh\nnested\n```\n````\n";
    let blocks = parse(md).unwrap();
    assert_eq!(
        blocks,
        vec![
            Block { line: 3, info: "sh".into(), text: "echo 1\n".into() },
            Block { line: 9, info: "toml file=a/b.toml".into(), text: "x = 1\n```\n".into() },
            Block { line: 14, info: "text".into(), text: "```sh\nnested\n```\n".into() },
        ]
    );
    let k: Vec<Kind> = blocks.iter().map(|b| kind(b).unwrap()).collect();
    assert_eq!(k, vec![Kind::Run, Kind::Write("a/b.toml".into()), Kind::Illustrative]);

    assert!(parse("```sh\nnever closed\n").unwrap_err().contains("line 1"));
    let bad = |info: &str| kind(&Block { line: 7, info: info.into(), text: String::new() });
    assert!(bad("bash").unwrap_err().contains("line 7"));
    assert!(bad("").is_err());
    assert!(bad("toml fille=x.toml").unwrap_err().contains("unknown attribute"));
    assert!(bad("toml file=../x.toml").is_err());
    assert!(bad("toml file=/tmp/x.toml").is_err());
    assert_eq!(bad("c file=loop.c"), Ok(Kind::Write("loop.c".into())));
}
