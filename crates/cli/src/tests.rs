use clap::Parser;

use super::*;

fn run_args(args: &[&str]) -> (Result<(), CliError>, String) {
    let cli = Cli::try_parse_from(args).unwrap();
    let mut out = Vec::new();
    let r = run(cli, &mut out);
    (r, String::from_utf8(out).unwrap())
}

#[test]
fn scenario_show_prints_the_shipped_file() {
    for name in BUILTIN_NAMES {
        let (r, out) = run_args(&["rmpc", "scenario", "show", name]);
        r.unwrap();
        assert_eq!(Scenario::from_toml_str(&out).unwrap(), Scenario::builtin(name).unwrap());
    }
    let (r, _) = run_args(&["rmpc", "scenario", "show", "nope"]);
    let e = r.unwrap_err();
    assert!(e.to_string().contains("unknown built-in scenario `nope`"), "{e}");
}

#[test]
fn scenario_list_and_check() {
    let (r, out) = run_args(&["rmpc", "scenario", "list"]);
    r.unwrap();
    assert_eq!(out.lines().count(), 3);
    assert!(out.contains("paper-scaled-cost"));
    let (r, out) = run_args(&["rmpc", "scenario", "check", "paper"]);
    r.unwrap();
    assert!(out.contains("4 states, 2 inputs, 3 modes"), "{out}");
}

#[test]
fn bad_files_name_file_and_field() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let p = dir.join("bad.toml");
    let text = Scenario::builtin_toml("paper-scaled").unwrap().replacen(
        "delay = 0.0025",
        "delay = 0.5",
        1,
    );
    std::fs::write(&p, text).unwrap();
    let ps = p.to_str().unwrap();
    for cmd in [
        vec!["rmpc", "scenario", "check", ps],
        vec!["rmpc", "simulate", "--scenario", ps],
        vec!["rmpc", "sets", "-s", ps],
    ] {
        let (r, _) = run_args(&cmd);
        let e = r.unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("bad.toml") && msg.contains("modes[3].delay") && msg.contains("0.5"),
            "{msg}"
        );
    }
    // A missing file is an I/O error naming it; a bare unknown word is an unknown built-in.
    let (r, _) = run_args(&["rmpc", "scenario", "check", "missing.toml"]);
    assert!(r.unwrap_err().to_string().contains("missing.toml"));
    let (r, _) = run_args(&["rmpc", "sets", "--scenario", "papr"]);
    assert!(r.unwrap_err().to_string().contains("unknown built-in scenario `papr`"));
}

#[test]
fn usage_errors_exit_with_two() {
    for args in [
        vec!["rmpc"],
        vec!["rmpc", "simulate", "--bogus"],
        vec!["rmpc", "simulate", "--steps", "many"],
        vec!["rmpc", "simulate", "--estimator", "gaussian"],
        vec!["rmpc", "scenario", "show"],
    ] {
        let e = Cli::try_parse_from(&args).unwrap_err();
        assert_eq!(e.exit_code(), 2, "{args:?}");
    }
    let help = Cli::try_parse_from(["rmpc", "--help"]).unwrap_err();
    assert_eq!(help.exit_code(), 0);
    let text = help.to_string();
    for word in ["simulate", "sets", "scenario", "rmpc scenario show paper-scaled"] {
        assert!(text.contains(word), "help lacks `{word}`");
    }
    let sim_help = Cli::try_parse_from(["rmpc", "simulate", "--help"]).unwrap_err().to_string();
    for word in ["--scenario", "--out", "paper-scaled-cost", "--seed", "--estimator"] {
        assert!(sim_help.contains(word), "simulate help lacks `{word}`");
    }
}

/// `rmpc qp` writes a QP whose stored solution is feasible and optimal for
/// the stored data (KKT residual checked here, independently of the solver),
/// and rejects out-of-range options.
#[test]
fn qp_export_is_a_consistent_problem() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let p = dir.join("qp.json");
    let path = p.to_str().unwrap();
    let (r, out) =
        run_args(&["rmpc", "qp", "--no-cache", "--step", "3", "--mode", "3", "--json", path]);
    r.unwrap();
    assert!(out.contains("Solved"), "{out}");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
    let mat = |k: &str| -> Vec<Vec<f64>> {
        v[k].as_array()
            .unwrap()
            .iter()
            .map(|r| r.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect())
            .collect()
    };
    let vec = |x: &serde_json::Value| -> Vec<f64> {
        x.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
    };
    let (hm, g) = (mat("h_matrix"), mat("g"));
    let (f, h, u) = (vec(&v["f"]), vec(&v["h"]), vec(&v["solution"]["u"]));
    let n = f.len();
    assert_eq!(u.len(), n);
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    // Feasibility and the stored objective.
    let hu: Vec<f64> = hm.iter().map(|r| dot(r, &u)).collect();
    let obj = 0.5 * dot(&u, &hu) + dot(&f, &u);
    let stored = v["solution"]["objective"].as_f64().unwrap();
    assert!((obj - stored).abs() <= 1e-9 * stored.abs().max(1.0));
    let active: Vec<usize> = (0..g.len()).filter(|&i| h[i] - dot(&g[i], &u) < 1e-9).collect();
    for i in 0..g.len() {
        assert!(dot(&g[i], &u) - h[i] <= 1e-9, "row {i} violated");
    }
    // Stationarity: −(HU + f) is a non-negative combination of the active rows
    // (projected gradient: minimize ‖Gₐᵀλ + HU + f‖ over λ ≥ 0 by NNLS
    // coordinate descent).
    let grad: Vec<f64> = (0..n).map(|j| hu[j] + f[j]).collect();
    let mut lam = vec![0.0; active.len()];
    let mut r = grad.clone();
    for _ in 0..2000 {
        for (a, &i) in active.iter().enumerate() {
            let gi = &g[i];
            let step = -dot(gi, &r) / dot(gi, gi);
            let new = (lam[a] + step).max(0.0);
            let d = new - lam[a];
            if d != 0.0 {
                for j in 0..n {
                    r[j] += d * gi[j];
                }
                lam[a] = new;
            }
        }
    }
    let scale = 1.0 + grad.iter().map(|x| x.abs()).fold(0.0, f64::max);
    let resid = r.iter().map(|x| x.abs()).fold(0.0, f64::max);
    assert!(resid <= 1e-6 * scale, "KKT stationarity residual {resid} (scale {scale})");

    let (r, _) = run_args(&["rmpc", "qp", "--no-cache", "--mode", "9", "--json", path]);
    assert!(r.unwrap_err().to_string().contains("--mode 9"));
    let (r, _) = run_args(&["rmpc", "qp", "--no-cache", "--step", "99999", "--json", path]);
    assert!(r.unwrap_err().to_string().contains("--step 99999"));
}

/// `rmpc sets --bracket` on the braking cart: outside-in converges within
/// the budget, so the maximal RCI set C∞ is known and brackets the terminal
/// set from outside (λ* ≤ 1, a shortfall ≥ 0, a volume share ≤ 1). The
/// shipped set is C∞ itself (`method = "max-rci"`): λ* = 1, no shortfall,
/// all of the volume; the LQR RPI set, asked for instead, is well inside
/// it (λ* ≈ 0.09–0.11, 14–18 % of its volume). A budget that is not a
/// positive number is a usage error.
#[test]
fn sets_bracket_the_terminal_set_by_the_maximal_one() {
    // (λ*, shortfall, volume share) of each mode's bracket line.
    let brackets = |scenario: &str| -> Vec<(f64, f64, f64)> {
        let (r, out) = run_args(&["rmpc", "sets", "-s", scenario, "--no-cache", "--bracket", "5"]);
        r.unwrap();
        let lines: Vec<&str> = out.lines().filter(|l| l.contains("C∞ is known")).collect();
        assert_eq!(lines.len(), 3, "{out}");
        let after = |l: &str, tag: &str| -> f64 {
            l.split(tag).nth(1).unwrap().split(' ').next().unwrap().parse().unwrap()
        };
        lines
            .iter()
            .map(|l| {
                (after(l, "λ* = "), after(l, "falls short of it by up to "), after(l, "and has "))
            })
            .collect()
    };
    let braking = concat!(env!("CARGO_MANIFEST_DIR"), "/../../campaigns/braking.toml");
    for (lambda, short, share) in brackets(braking) {
        assert!((lambda - 1.0).abs() <= 1e-4, "shipped C is C∞: λ* = {lambda}");
        assert!((0.0..=1e-9).contains(&short), "shipped C is C∞: shortfall {short}");
        assert!((0.999..=1.0).contains(&share), "shipped C is C∞: volume share {share}");
    }
    let text = include_str!("../../../campaigns/braking.toml")
        .replace("method = \"max-rci\"\n", "method = \"max-rpi-lqr\"\n");
    assert!(text.contains("method = \"max-rpi-lqr\"\n"));
    let tmp = tempfile::tempdir().unwrap();
    let rpi = tmp.path().join("rpi.toml");
    std::fs::write(&rpi, text).unwrap();
    for (lambda, short, share) in brackets(rpi.to_str().unwrap()) {
        assert!(lambda > 0.0 && lambda < 0.5, "the RPI set is well inside C∞: λ* = {lambda}");
        assert!(short > 1.0, "the RPI set is well inside C∞: shortfall {short}");
        assert!(share > 0.0 && share < 0.5, "the RPI set is well inside C∞: share {share}");
    }
    for bad in ["0", "-1", "nan", "soon"] {
        let e = Cli::try_parse_from(["rmpc", "sets", "--bracket", bad]).unwrap_err();
        assert_eq!(e.exit_code(), 2, "{bad}");
    }
}

/// `rmpc sets` says when a terminal set is a fallback and why: the braking
/// cart's outside-in iteration needs 22–26 iterations, so with a cap of 3
/// its shipped max-rci falls back to inside-out growth, itself capped at 2
/// steps; with the shipped caps (400, 30) it converges and says nothing.
#[test]
fn sets_say_which_method_fell_back_and_why() {
    let text = include_str!("../../../campaigns/braking.toml").replace(
        "method = \"max-rci\"\nmax_iter = 400\ngrowth_iter = 30",
        "method = \"max-rci\"\nmax_iter = 3\ngrowth_iter = 2",
    );
    assert!(text.contains("max_iter = 3"));
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("capped.toml");
    std::fs::write(&p, text).unwrap();
    let (r, out) = run_args(&["rmpc", "sets", "-s", p.to_str().unwrap(), "--no-cache"]);
    r.unwrap();
    let notes = out.lines().filter(|l| l.contains("fell back: the scenario asks for max-rci"));
    let notes: Vec<&str> = notes.collect();
    assert_eq!(notes.len(), 3, "{out}");
    assert!(notes.iter().all(|l| l.contains("cap of 3 iterations (`terminal.max_iter`)")), "{out}");
    assert!(notes.iter().all(|l| l.contains("cap of 2 steps")), "{out}");
    // The shipped method is what it asks for, converged: no note.
    let braking = concat!(env!("CARGO_MANIFEST_DIR"), "/../../campaigns/braking.toml");
    let (r, out) = run_args(&["rmpc", "sets", "-s", braking, "--no-cache"]);
    r.unwrap();
    assert!(!out.contains("fell back") && !out.contains("stopped at a cap"), "{out}");
    assert_eq!(out.matches("terminal set C(δ, ε): max-rci, ").count(), 3, "{out}");
}

/// `rmpc sets --bracket S --checkpoint DIR` is a resumable job: a
/// checkpoint per mode after every iteration; running it again without
/// `--resume` is refused (nothing overwritten), with `--resume` it goes on;
/// `--resume` needs `--checkpoint`, which needs `--bracket`.
#[test]
fn sets_checkpoint_the_outside_in_job_and_resume_it() {
    let braking = concat!(env!("CARGO_MANIFEST_DIR"), "/../../campaigns/braking.toml");
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("ck");
    let d = dir.to_str().unwrap();
    let base =
        ["rmpc", "sets", "-s", braking, "--no-cache", "--bracket", "1e-9", "--checkpoint", d];
    let (r, out) = run_args(&base);
    r.unwrap();
    assert!(out.contains("C ⊆ C∞ ⊆ Ω_1 "), "{out}");
    let first = std::fs::read_to_string(dir.join("mode-1.txt")).unwrap();
    assert!(first.contains("\niteration 1\n"), "{first}");
    let (r, _) = run_args(&base);
    let e = r.unwrap_err();
    let chain = anytime::error_chain(&e);
    assert!(chain.contains("mode-1.txt") && chain.contains("resume it"), "{chain}");
    assert_eq!(std::fs::read_to_string(dir.join("mode-1.txt")).unwrap(), first);
    let mut resumed = base.to_vec();
    resumed.push("--resume");
    let (r, out) = run_args(&resumed);
    r.unwrap();
    assert!(out.contains("C ⊆ C∞ ⊆ Ω_2 "), "{out}");
    for bad in [vec!["rmpc", "sets", "--resume"], vec!["rmpc", "sets", "--checkpoint", d]] {
        let e = Cli::try_parse_from(&bad).unwrap_err();
        assert_eq!(e.exit_code(), 2, "{bad:?}");
    }
}
