//! The golden fixtures and the shipped terminal sets are current, and the
//! braking cart of `campaigns/braking.toml` ships its maximal RCI set.
//!
//! Tolerances: offline numbers agree to a relative 1e-9, closed-loop
//! metrics to 1e-6 (a 400-step closed loop amplifies round-off differences
//! between machines); strings and integers exactly.

use std::sync::{Arc, Mutex};

use invariant::{System, VerifyOptions, verify_feedback, verify_rci};
use mpc::{ModeData, TerminalChoice, TerminalKey, TerminalMethod, TerminalRecord, TerminalStore};
use polytope::{LinearMap, Tol};
use sim::Scenario;
use sim::fixtures::{fixtures, json_mismatch};
use sim::offline::SetStore;
use sim::scenario::BUILTIN_NAMES;
use sim::store::shipped;

const STALE: &str = "run `cargo xtask fixtures` and commit";

fn fixtures_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures")
}

#[track_caller]
fn compare(path: std::path::PathBuf, fresh: serde_json::Value, rel: f64) {
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: {e}; {STALE}", path.display()));
    let old: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(old["schema"], sim::fixtures::FIXTURE_SCHEMA, "{}", path.display());
    if let Some(m) = json_mismatch(&old, &fresh, rel, 1e-12) {
        panic!("{} is stale: {m}; {STALE}", path.display());
    }
}

#[test]
fn golden_files_are_current() {
    let store = Arc::new(SetStore::standard(None));
    for name in BUILTIN_NAMES {
        let s = Scenario::builtin(name).unwrap();
        let (off, cl) = fixtures(&s, Some(store.clone() as Arc<dyn TerminalStore>)).unwrap();
        compare(
            fixtures_dir().join(name).join("offline.json"),
            serde_json::to_value(&off).unwrap(),
            1e-9,
        );
        compare(
            fixtures_dir().join(name).join("closed-loop.json"),
            serde_json::to_value(&cl).unwrap(),
            1e-6,
        );
    }
}

/// Reads the shipped sets only and records the keys asked for and not found.
struct Probe {
    misses: Mutex<Vec<TerminalKey>>,
}

impl TerminalStore for Probe {
    fn load(&self, key: &TerminalKey) -> Option<TerminalRecord> {
        let t = shipped().unwrap().get(key).cloned();
        if t.is_none()
            && let Ok(mut m) = self.misses.lock()
        {
            m.push(key.clone());
        }
        t
    }
    fn store(&self, _: &TerminalKey, _: &TerminalRecord) {}
}

#[test]
fn shipped_terminal_sets_are_current_and_invariant() {
    let probe = Probe { misses: Mutex::new(Vec::new()) };
    let mut checked = 0;
    for name in ["paper-scaled", "paper-scaled-cost"] {
        let s = Scenario::builtin(name).unwrap();
        let cfg = s.rmpc_config().unwrap();
        for m in &s.modes {
            let data = ModeData::build(&cfg, m.delay, m.eps.scale(), Some(&probe), &mut |_| {
                std::ops::ControlFlow::Continue(())
            })
            .unwrap();
            // Independent check of eq. (13): C is invariant for
            // z⁺ = (Â + B̂K) z + L_N F̂ ŵ, ŵ ∈ Ŵ(ε, ε), and lies in Z_N(ε, ε).
            let t = data.tightening();
            let w =
                LinearMap::new(t.lf_n().to_owned(), t.w_hat(m.eps.scale(), m.eps.scale()).unwrap());
            let e = data.expanded();
            let sys = System::new(e.a_hat.clone(), e.b_hat.clone(), w).unwrap();
            let c = &data.terminal().set;
            let v = verify_feedback(&sys, data.terminal_gain(), c, None, Tol::DEFAULT).unwrap();
            assert!(
                v.holds,
                "{name} mode δ = {}: shipped C is not invariant (margin {})",
                m.delay, v.worst_margin
            );
            let zn = t.stage_set(s.horizon, m.eps.scale(), m.eps.scale());
            assert!(c.is_subset_of(&zn, Tol::DEFAULT).unwrap(), "{name}: C ⊄ Z_N(ε, ε)");
            checked += 1;
        }
    }
    let misses = probe.misses.lock().unwrap();
    assert!(misses.is_empty(), "no shipped terminal set for keys {misses:?}; {STALE}");
    assert_eq!(checked, 6);
}

/// The braking cart (`campaigns/braking.toml`) ships the converged
/// outside-in maximal RCI set C∞ in every mode, as the feasible-region
/// study picks (docs/reproduction.md, "What a bigger terminal set buys":
/// with it N = 5 has the region the LQR RPI set needs N = 50 for). Each set
/// is computed here (no store), its recorded verdict holds within the
/// mode's tolerance (a margin ≥ −tol: `invariant::Verdict::worst_margin` is
/// a slack, negative when violated), an independent exact RCI verification
/// of eq. (13) holds, it lies in Z_N(ε, ε) and contains the LQR RPI set.
/// Fails if the method is reverted to `max-rpi-lqr` or falls back.
#[test]
fn braking_ships_the_maximal_rci_set_in_every_mode() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../campaigns/braking.toml");
    let s = Scenario::read_toml_file(&path).unwrap();
    let cfg = s.rmpc_config().unwrap();
    assert_eq!(
        cfg.terminal.choice,
        TerminalChoice::MaxRci { fallback: true },
        "method = \"max-rci\""
    );
    let mut rpi_cfg = cfg.clone();
    rpi_cfg.terminal.choice = TerminalChoice::MaxRpiLqr;
    let mut go = |_: &mpc::Progress| std::ops::ControlFlow::Continue(());
    assert_eq!(s.modes.len(), 3);
    for (i, m) in s.modes.iter().enumerate() {
        let eps = m.eps.scale();
        let data = ModeData::build(&cfg, m.delay, eps, None, &mut go).unwrap();
        let term = data.terminal();
        let tol = data.tol();
        assert_eq!(term.method, TerminalMethod::MaxRci, "mode {}: not the converged C∞", i + 1);
        assert!(
            term.iterations > 0 && term.iterations < cfg.terminal.max_iter,
            "mode {}: {} iterations",
            i + 1,
            term.iterations
        );
        let margin = term.verified.expect("the terminal set is verified");
        assert!(margin >= -tol.abs, "mode {}: recorded margin {margin} < −{}", i + 1, tol.abs);
        // Independent exact check of eq. (13a): C is RCI for
        // z⁺ = Âz + B̂u + L_N F̂ ŵ, ŵ ∈ Ŵ(ε, ε), and lies in Z_N(ε, ε).
        let t = data.tightening();
        let w = LinearMap::new(t.lf_n().to_owned(), t.w_hat(eps, eps).unwrap());
        let e = data.expanded();
        let sys = System::new(e.a_hat.clone(), e.b_hat.clone(), w).unwrap();
        let v = verify_rci(&sys, &term.set, None, &VerifyOptions { tol, ..Default::default() })
            .unwrap();
        assert!(v.holds, "mode {}: C∞ is not RCI (margin {})", i + 1, v.worst_margin);
        let zn = t.stage_set(s.horizon, eps, eps);
        assert!(term.set.is_subset_of(&zn, tol).unwrap(), "mode {}: C ⊄ Z_N(ε, ε)", i + 1);
        // The maximal RCI set contains every RCI set in Z_N, the RPI one included.
        let rpi = ModeData::build(&rpi_cfg, m.delay, eps, None, &mut go).unwrap();
        assert_eq!(rpi.terminal().method, TerminalMethod::MaxRpiLqr);
        assert!(
            rpi.terminal().set.is_subset_of(&term.set, tol).unwrap(),
            "mode {}: RPI ⊄ C∞",
            i + 1
        );
    }
}
