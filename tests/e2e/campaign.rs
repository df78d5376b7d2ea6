//! `rmpc campaign` end to end: shards merged equal the unsharded output,
//! an interrupted campaign resumes to the same output, bad campaign files
//! give clear errors (file, field, reason; exit 1), and every selection rule
//! keeps Theorems 1–2 in closed loop (S and U hold, no infeasible step)
//! over seeds with uniform and worst-case vertex errors.
//!
//! Grids are tiny (α × estimator × seeds, ε of the shipped terminal sets,
//! a few steps) so that this target runs in seconds.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use campaign::table::{Row, read_csv};
use campaign::{Campaign, CampaignError, RunOptions};
use clap::Parser;
use cli::{Cli, run};
use sim::offline::SetStore;

/// A fresh temporary folder for the test `name` (removed when dropped).
fn dir(name: &str) -> tempfile::TempDir {
    tempfile::Builder::new().prefix(&format!("e2e-campaign-{name}-")).tempdir().unwrap()
}

const TINY: &str = r#"
name = "tiny"
scenario = "paper-scaled-cost"
steps = 6
[grid]
alpha = [0.0, 100.0]
estimator = ["uniform", "vertex"]
seeds = 3
[controllers]
rules = ["paper", "interval", "hysteresis:0.01"]
"#;

fn opts() -> RunOptions {
    RunOptions::default().with_store(Arc::new(SetStore::standard(None)))
}

/// The trace.csv of `out`, without its two wall-time columns
/// (`step_time_us`, `prepare_time_us`).
fn trace_without_time(out: &Path) -> String {
    let text = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    let rows: Vec<Vec<&str>> = text.lines().map(|l| l.split(',').collect()).collect();
    let timed = |c: &str| c == "step_time_us" || c == "prepare_time_us";
    let keep: Vec<usize> = (0..rows[0].len()).filter(|&j| !timed(rows[0][j])).collect();
    assert_eq!(keep.len() + 2, rows[0].len(), "two timing columns in {:?}", rows[0]);
    rows.iter()
        .map(|r| keep.iter().map(|&j| r[j]).collect::<Vec<_>>().join(","))
        .collect::<Vec<_>>()
        .join("\n")
}

fn deterministic(rows: &[Row]) -> Vec<String> {
    rows.iter().map(|r| r.clone().without_time().to_csv().unwrap()).collect()
}

fn cli(args: &[&str]) -> Result<String, String> {
    let cli = Cli::try_parse_from(args).map_err(|e| e.to_string())?;
    let mut out = Vec::new();
    match run(cli, &mut out) {
        Ok(()) => Ok(String::from_utf8(out).unwrap()),
        Err(e) => {
            // As `main` prints it: the error and its sources.
            let mut msg = e.to_string();
            let mut src = std::error::Error::source(&e);
            while let Some(s) = src {
                msg += &format!(": {s}");
                src = s.source();
            }
            Err(msg)
        }
    }
}

#[test]
fn merged_shards_equal_the_unsharded_campaign() {
    let c = Campaign::from_toml_str(TINY, None).unwrap();
    let tmp = dir("shards");
    let d = tmp.path();
    let whole = campaign::run(&c, &d.join("whole"), &opts()).unwrap();
    assert_eq!(whole.runs, 2 * 2 * 3);
    assert_eq!(whole.rows.len(), 12 * (3 + 3));
    let mut shards = Vec::new();
    let mut sizes = Vec::new();
    for k in 1..=3 {
        let p = d.join(format!("shard{k}"));
        let o = campaign::run(&c, &p, &opts().with_shard(k, 3)).unwrap();
        sizes.push(o.runs);
        shards.push(p);
    }
    assert_eq!(sizes, vec![4, 4, 4], "a deterministic, balanced assignment");
    // Merge through the command line.
    let merged = d.join("merged");
    let text = cli(&[
        "rmpc",
        "campaign",
        "merge",
        shards[0].to_str().unwrap(),
        shards[1].to_str().unwrap(),
        shards[2].to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
        "--no-plots",
    ])
    .unwrap();
    assert!(text.contains("merged 3 folders: 72 rows"), "{text}");
    let a = read_csv(&d.join("whole/runs.csv")).unwrap();
    let b = read_csv(&merged.join("runs.csv")).unwrap();
    assert_eq!(deterministic(&a), deterministic(&b));
    let cells_a = std::fs::read_to_string(d.join("whole/cells.csv")).unwrap();
    let cells_b = std::fs::read_to_string(merged.join("cells.csv")).unwrap();
    assert_eq!(cells_a, cells_b);
    // Two shards only do not make the whole campaign, and say so in the pairs.
    let part = d.join("part");
    campaign::merge(&shards[..2], &part, &opts()).unwrap();
    let p = read_csv(&part.join("runs.csv")).unwrap();
    assert_eq!(p.len(), 8 * 6);
    // A folder of another campaign is refused.
    let other = Campaign::from_toml_str(&TINY.replace("seeds = 3", "seeds = 2"), None).unwrap();
    let e = campaign::run(&other, &d.join("whole"), &opts()).unwrap_err();
    assert!(matches!(e, CampaignError::Mismatch(_)), "{e}");
    let o2 = d.join("other");
    campaign::run(&other, &o2, &opts().with_shard(1, 4)).unwrap();
    let e = campaign::merge(&[shards[0].clone(), o2], &d.join("bad"), &opts()).unwrap_err();
    assert!(e.to_string().contains("campaign"), "{e}");
}

#[test]
fn an_interrupted_campaign_resumes_to_the_same_output() {
    let c = Campaign::from_toml_str(TINY, None).unwrap();
    let tmp = dir("resume");
    let d = tmp.path();
    let full = campaign::run(&c, &d.join("full"), &opts()).unwrap();
    assert_eq!((full.skipped, full.done), (0, 12));
    // Keep the header, the rows of the first 5 runs, part of a 6th run and a
    // line cut in the middle (as a killed process leaves it).
    let out = d.join("cut");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::copy(d.join("full/campaign.json"), out.join("campaign.json")).unwrap();
    let text = std::fs::read_to_string(d.join("full/runs.csv")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let keep = 1 + 5 * 6 + 2;
    let mut cut = lines[..keep].join("\n");
    cut.push('\n');
    cut.push_str(&lines[keep][..10]);
    std::fs::write(out.join("runs.csv"), cut).unwrap();
    let again = campaign::run(&c, &out, &opts()).unwrap();
    assert_eq!((again.skipped, again.done), (5, 7));
    assert_eq!(deterministic(&full.rows), deterministic(&again.rows));
    // Nothing left to do.
    let third = campaign::run(&c, &out, &opts()).unwrap();
    assert_eq!((third.skipped, third.done), (12, 0));
}

/// Theorems 1–2 for every rule: with a feasible first step, x ∈ S, u ∈ U and
/// no infeasible step, over seeds, for uniform and vertex errors.
#[test]
fn every_selection_rule_keeps_the_constraints_in_closed_loop() {
    let text = r#"
name = "theorem2"
scenario = "paper-scaled-cost"
steps = 60
[grid]
alpha = [0.0, 100.0]
estimator = ["uniform", "vertex"]
initial_mode = [1, 3]
seeds = 2
seed_start = 11
[controllers]
rules = ["paper", "interval", "value", "hysteresis:0.05"]
"#;
    let c = Campaign::from_toml_str(text, None).unwrap();
    let tmp = dir("theorem2");
    let d = tmp.path();
    let o = campaign::run(&c, d, &opts()).unwrap();
    assert_eq!(o.rows.len(), 16 * 7);
    for r in &o.rows {
        assert_eq!(r.status, campaign::Status::Ok, "{}", r.to_csv().unwrap());
        assert_eq!(r.infeasible_steps, 0, "{}", r.to_csv().unwrap());
        assert!(r.min_state_margin >= 0.0 && r.min_input_margin >= 0.0, "{}", r.to_csv().unwrap());
    }
    // The rules do choose differently: with α = 100 the interval and value
    // rules do not follow the paper's mode sequence on every run.
    let modes = |rule: &str| -> Vec<String> {
        o.rows
            .iter()
            .filter(|r| r.controller == rule && r.alpha == 100.0)
            .map(|r| r.mode_steps.clone())
            .collect()
    };
    assert_ne!(modes("anytime:paper"), modes("anytime:interval"));
    assert_ne!(modes("anytime:paper"), modes("anytime:value"));
}

fn write(d: &Path, name: &str, text: &str) -> PathBuf {
    let p = d.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn bad_campaign_files_name_the_file_the_field_and_the_reason() {
    let tmp = dir("errors");
    let d = tmp.path();
    let out = d.join("out");
    let out = out.to_str().unwrap();
    let bad_scenario = sim::Scenario::builtin_toml("paper-scaled-cost").unwrap().replacen(
        "eps = 0.005",
        "eps = -1.0",
        1,
    );
    write(d, "bad-scenario.toml", &bad_scenario);
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        ("unknown-key.toml", TINY.replace("seeds = 3", "seeds = 3\nseedz = 4"), vec!["unknown-key.toml", "seedz"]),
        (
            "negative-scale.toml",
            TINY.replace("seeds = 3", "seeds = 3\neps_scale = [1.0, -2.0]"),
            vec!["negative-scale.toml", "field `grid.eps_scale[1]`", "-2"],
        ),
        (
            "bad-rule.toml",
            TINY.replace("\"interval\"", "\"best\""),
            vec!["field `controllers.rules[1]`", "unknown selection rule `best`"],
        ),
        (
            "bad-margin.toml",
            TINY.replace("hysteresis:0.01", "hysteresis:2"),
            vec!["field `controllers.rules[2]`", "[0, 1)"],
        ),
        (
            "bad-mode.toml",
            TINY.replace("[controllers]", "[controllers]\nfixed = [1, 4]"),
            vec!["field `controllers.fixed[1]`", "1..=3"],
        ),
        (
            "delay.toml",
            TINY.replace("seeds = 3", "seeds = 3\ndelay = [[0.01, 0.005, 0.5]]"),
            vec!["field `grid.delay[0]`", "0.5"],
        ),
        (
            "short-eps.toml",
            TINY.replace("seeds = 3", "seeds = 3\neps = [[0.001, 0.002]]"),
            vec!["field `grid.eps[0]`", "expected 3 entries"],
        ),
        (
            "box.toml",
            TINY.replace("seeds = 3", "seeds = 3\n[grid.x0_box]\nlo = [30.0, 30.0, 0.0, 0.0]\nhi = [50.0, 30.0, 0.0, 0.0]"),
            vec!["field `grid.x0_box`", "not inside S"],
        ),
        (
            "zero-seeds.toml",
            TINY.replace("seeds = 3", "seeds = 0"),
            vec!["field `grid.seeds`", "at least 1"],
        ),
        (
            "base.toml",
            TINY.replace("\"paper-scaled-cost\"", "\"bad-scenario.toml\""),
            vec!["base scenario", "bad-scenario.toml", "modes[2].eps"],
        ),
        (
            "missing-base.toml",
            TINY.replace("\"paper-scaled-cost\"", "\"nowhere.toml\""),
            vec!["base scenario", "nowhere.toml", "cannot read"],
        ),
        ("malformed.toml", TINY.replace("alpha = [", "alpha = [[[["), vec!["malformed.toml"]),
    ];
    for (name, text, needles) in cases {
        let p = write(d, name, &text);
        let msg = cli(&["rmpc", "campaign", p.to_str().unwrap(), "--out", out, "--no-cache"])
            .expect_err(name);
        for n in needles {
            assert!(msg.contains(n), "{name}: `{n}` not in: {msg}");
        }
    }
    // A missing campaign file.
    let msg = cli(&["rmpc", "campaign", d.join("nope.toml").to_str().unwrap()]).unwrap_err();
    assert!(msg.contains("nope.toml") && msg.contains("cannot read"), "{msg}");
    // Usage errors are clap's (exit 2): a bad shard.
    let e = Cli::try_parse_from(["rmpc", "campaign", "x.toml", "--shard", "4/3"]).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("1 ≤ K ≤ N"), "{e}");
    // Nothing was written for the bad files.
    assert!(!Path::new(out).join("runs.csv").exists());
}

/// The same campaign gives the same bytes (every column but `time_s`) with a
/// cold cache, a warm cache and no cache, for one and two worker threads,
/// and as three shards merged: the braking cart has no shipped terminal
/// sets, so its sets are computed in some runs and read back in others
/// (before, a set read from the cache was renormalized a second time and
/// decided differently in the last bits: 7 of 1 800 rows differed between
/// a cold and a warm run).
#[test]
fn results_do_not_depend_on_the_cache_or_the_parallelism() {
    let braking = Path::new(env!("CARGO_MANIFEST_DIR")).join("../campaigns/braking.toml");
    let text = format!(
        r#"
name = "determinism"
scenario = "{}"
steps = 25
[grid]
alpha = [0.0, 10.0]
eps_scale = [0.5, 2.0]
seeds = 3
[grid.x0_box]
lo = [6.0, 2.0]
hi = [8.5, 2.6]
seed = 5
[controllers]
rules = ["paper", "interval"]
"#,
        braking.display()
    );
    let c = Campaign::from_toml_str(&text, None).unwrap();
    let tmp = dir("determinism");
    let d = tmp.path();
    let cache = d.join("cache");
    let with_cache =
        || RunOptions::default().with_store(Arc::new(SetStore::standard(Some(&cache))));
    let cold = campaign::run(&c, &d.join("cold"), &with_cache().with_jobs(2)).unwrap();
    assert!(std::fs::read_dir(&cache).unwrap().count() > 0, "the cold run filled the cache");
    let warm = campaign::run(&c, &d.join("warm"), &with_cache().with_jobs(1)).unwrap();
    let none = campaign::run(&c, &d.join("none"), &opts().with_jobs(2)).unwrap();
    let reference = deterministic(&cold.rows);
    assert_eq!(reference.len(), 4 * 3 * 5);
    assert_eq!(deterministic(&warm.rows), reference, "warm cache");
    assert_eq!(deterministic(&none.rows), reference, "no cache");
    let shards: Vec<PathBuf> = (1..=3)
        .map(|k| {
            let p = d.join(format!("shard{k}"));
            campaign::run(&c, &p, &with_cache().with_shard(k, 3).with_jobs(1)).unwrap();
            p
        })
        .collect();
    let merged = campaign::merge(&shards, &d.join("merged"), &opts()).unwrap();
    assert_eq!(deterministic(&merged.rows), reference, "shards merged");
}

/// `rmpc simulate` gives the same trace (every column but the step time)
/// with a cold cache, a warm one, `--no-cache`, `--parallel` (auto) and
/// `--parallel rayon`.
#[test]
fn simulate_does_not_depend_on_the_cache_or_the_parallelism() {
    let braking = Path::new(env!("CARGO_MANIFEST_DIR")).join("../campaigns/braking.toml");
    let tmp = dir("simulate");
    let d = tmp.path();
    let cache = d.join("cache");
    let run = |name: &str, extra: &[&str]| -> String {
        let out = d.join(name);
        let mut args = vec![
            "rmpc",
            "simulate",
            "-s",
            braking.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--no-plots",
            "--steps",
            "40",
        ];
        args.extend_from_slice(extra);
        cli(&args).unwrap();
        trace_without_time(&out)
    };
    let c = cache.to_str().unwrap();
    let cold = run("cold", &["--cache", c]);
    let warm = run("warm", &["--cache", c]);
    let none = run("none", &["--no-cache"]);
    let auto = run("parallel", &["--cache", c, "--parallel"]);
    let rayon = run("rayon", &["--cache", c, "--parallel", "rayon"]);
    assert!(cold.lines().count() > 40);
    assert_eq!(warm, cold, "warm cache");
    assert_eq!(none, cold, "--no-cache");
    assert_eq!(auto, cold, "--parallel (auto)");
    assert_eq!(rayon, cold, "--parallel rayon");
}

/// `rmpc build` then `rmpc simulate --tables`: every controller of the
/// 400-step default loop decides bit for bit as on tables built in the
/// process (trace.csv equal on every column but the step time), with the
/// Gram matrices in the file and without; a file of another scenario's
/// problem and a truncated file are errors that name the file.
#[test]
fn simulate_on_a_tables_file_equals_simulate_on_built_tables() {
    let tmp = dir("tables-file");
    let d = tmp.path();
    let trace = |name: &str, extra: &[&str]| -> String {
        let out = d.join(name);
        let mut args = vec!["rmpc", "simulate", "-o", out.to_str().unwrap(), "--no-plots"];
        args.extend_from_slice(extra);
        cli(&args).unwrap();
        trace_without_time(&out)
    };
    let full = d.join("full.rmpc");
    let said = cli(&["rmpc", "build", "-o", full.to_str().unwrap()]).unwrap();
    assert!(said.contains("fingerprint") && said.contains("wrote"), "{said}");
    // The option that left the Gram matrices out is gone with them.
    let e = cli(&["rmpc", "build", "--no-gram", "-o", full.to_str().unwrap()]).unwrap_err();
    assert!(e.contains("--no-gram"), "{e}");
    let built = trace("built", &[]);
    assert_eq!(built.lines().count(), 1 + 4 * 400, "Algorithm 1 and 3 fixed modes, 400 steps");
    assert_eq!(trace("full", &["--tables", full.to_str().unwrap()]), built, "loaded");
    let lean = d.join("lean.rmpc");
    std::fs::copy(&full, &lean).unwrap();
    let out = d.join("x");
    let e = cli(&[
        "rmpc",
        "simulate",
        "-s",
        "paper",
        "--tables",
        full.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ])
    .unwrap_err();
    assert!(e.contains("full.rmpc") && e.contains("another problem"), "{e}");
    let mut bytes = std::fs::read(&lean).unwrap();
    bytes.truncate(bytes.len() / 2);
    std::fs::write(&lean, &bytes).unwrap();
    let e =
        cli(&["rmpc", "simulate", "--tables", lean.to_str().unwrap(), "-o", out.to_str().unwrap()])
            .unwrap_err();
    assert!(e.contains("lean.rmpc") && e.contains("truncated"), "{e}");
}
