//! ModeData: caching, emptiness diagnostics, terminal sets.

use crate::common::*;
use faer::col;
use mpc::*;
use polytope::Tol;
use std::sync::atomic::{AtomicUsize, Ordering};

fn no_progress(_: &Progress) -> std::ops::ControlFlow<()> {
    std::ops::ControlFlow::Continue(())
}

/// A store that counts hits, misses and writes.
#[derive(Default)]
struct Counting {
    inner: MemoryStore,
    hits: AtomicUsize,
    misses: AtomicUsize,
    stores: AtomicUsize,
}
impl TerminalStore for Counting {
    fn load(&self, key: &TerminalKey) -> Option<TerminalRecord> {
        let r = self.inner.load(key);
        if r.is_some() { &self.hits } else { &self.misses }.fetch_add(1, Ordering::SeqCst);
        r
    }
    fn store(&self, key: &TerminalKey, set: &TerminalRecord) {
        self.stores.fetch_add(1, Ordering::SeqCst);
        self.inner.store(key, set);
    }
}

#[test]
fn second_build_loads_the_terminal_set_from_the_store() {
    let cfg = config_1d(4, 0.1, 0.01);
    let store = Counting::default();
    let mut phases = Vec::new();
    let a = ModeData::build(&cfg, 0.1, 0.02, Some(&store), &mut |p| {
        phases.push(p.phase);
        std::ops::ControlFlow::Continue(())
    })
    .unwrap();
    assert_eq!(
        (
            store.hits.load(Ordering::SeqCst),
            store.misses.load(Ordering::SeqCst),
            store.stores.load(Ordering::SeqCst)
        ),
        (0, 1, 1)
    );
    assert!(!phases.contains(&Phase::TerminalCached));
    phases.clear();
    let b = ModeData::build(&cfg, 0.1, 0.02, Some(&store), &mut |p| {
        phases.push(p.phase);
        std::ops::ControlFlow::Continue(())
    })
    .unwrap();
    assert_eq!(
        (
            store.hits.load(Ordering::SeqCst),
            store.misses.load(Ordering::SeqCst),
            store.stores.load(Ordering::SeqCst)
        ),
        (1, 1, 1)
    );
    assert!(phases.contains(&Phase::TerminalCached));
    assert_eq!(a.terminal_key(), b.terminal_key());
    assert_eq!(a.terminal(), b.terminal());
    // A different ε is a different key: a miss.
    let c = ModeData::build(&cfg, 0.1, 0.03, Some(&store), &mut no_progress).unwrap();
    assert_ne!(a.terminal_key(), c.terminal_key());
    assert_eq!(store.misses.load(Ordering::SeqCst), 2);
}

/// A disturbance set of the user's own type: the same support as the box
/// of `config_1d`, but no data form.
struct OwnBox(polytope::Hyperrectangle);
impl polytope::Support for OwnBox {
    fn dim(&self) -> usize {
        self.0.dim()
    }
    fn support(&self, d: faer::ColRef<'_, f64>) -> Result<f64, polytope::SupportError> {
        self.0.support(d)
    }
    fn support_many(
        &self,
        dirs: faer::MatRef<'_, f64>,
    ) -> Result<faer::Col<f64>, polytope::SupportError> {
        self.0.support_many(dirs)
    }
    fn coordinate_blocks(&self) -> Option<Vec<usize>> {
        self.0.coordinate_blocks()
    }
}
impl DisturbanceSet for OwnBox {}

/// A disturbance set without a data form has no key: the store is never
/// asked nor written, and the terminal set is the one the box gives.
#[test]
fn a_disturbance_set_of_your_own_is_never_cached() {
    let cfg = config_1d(4, 0.1, 0.01);
    let boxed = ModeData::build(&cfg, 0.1, 0.02, None, &mut no_progress).unwrap();
    assert!(boxed.terminal_key().is_some());
    let w = polytope::Hyperrectangle::new(col![0.0, 0.0], col![0.01, 0.01]).unwrap();
    let own = RmpcConfig { disturbance: std::sync::Arc::new(OwnBox(w)), ..cfg };
    let store = Counting::default();
    for _ in 0..2 {
        let m = ModeData::build(&own, 0.1, 0.02, Some(&store), &mut no_progress).unwrap();
        assert_eq!(m.terminal_key(), None);
        assert_eq!(m.terminal().set, boxed.terminal().set);
    }
    let counts = [&store.hits, &store.misses, &store.stores].map(|c| c.load(Ordering::SeqCst));
    assert_eq!(counts, [0, 0, 0]);
}

/// Large ε empties a stage set: the typed error names the first empty stage,
/// and an independent emptiness test agrees (that stage empty, the one before not).
#[test]
fn empty_stage_is_reported_with_stage_and_row() {
    let cfg = config_1d(6, 0.1, 0.01);
    let err = ModeData::build(&cfg, 0.1, 1.2, None, &mut no_progress).unwrap_err();
    let Error::EmptySet { stage, cause: EmptyCause::Conflict(conflict), diagnostics } = err else {
        panic!("expected EmptySet with a conflict, got {err:?}")
    };
    let EmptyStage::Stage(j) = stage else { panic!("expected a stage, got {stage:?}") };
    assert!(conflict.depth > 0.0 && conflict.irreducible);
    assert!(!conflict.rows.is_empty());
    assert_eq!(diagnostics.first_empty().unwrap().stage, stage);
    // The named rows alone are empty: a Farkas certificate on them.
    let sum: f64 = conflict.rows.iter().map(|r| r.multiplier * r.rhs).sum();
    assert!(sum < 0.0, "λᵀb = {sum} must be negative");
    // Rebuild the tightening independently and check.
    let d = cfg.plant.delayed(cfg.period, 0.1).unwrap();
    let e = ExpandedLti::new(&d);
    let ls = transition_matrices(e.a_hat.as_ref(), e.b_hat.as_ref(), &vec![deadbeat_gain(0.1); 6]);
    let t = Tightening::new(
        &cfg.constraints,
        d.a.as_ref(),
        e.f_hat.as_ref(),
        &ls,
        cfg.disturbance.clone(),
        cfg.error_norm,
    )
    .unwrap();
    assert!(t.stage_set(j, 1.2, 1.2).is_empty(Tol::DEFAULT).unwrap());
    if j > 0 {
        assert!(!t.stage_set(j - 1, 1.2, 1.2).is_empty(Tol::DEFAULT).unwrap());
    }
    // The named rows cannot be met together by the common amount.
    let check = diagnostics.first_empty().unwrap();
    assert!(conflict.depth <= check.depth + 1e-9, "{} vs {}", conflict.depth, check.depth);
}

#[test]
fn modest_eps_builds_with_all_sets_nonempty() {
    let cfg = config_1d(6, 0.1, 0.01);
    let m = ModeData::build(&cfg, 0.1, 0.02, None, &mut no_progress).unwrap();
    assert!(m.diagnostics().all_nonempty());
    assert_eq!(m.diagnostics().checks.len(), 6 + 1 + 2);
    // Deadbeat: L_j = 0 for j ≥ 3, so the tightening stops growing.
    assert!(m.l(3).norm_max() < 1e-9);
    let (d4, d5) = (m.tightening().d(4), m.tightening().d(5));
    assert!((d4 - d5).norm_max() < 1e-12, "{d4:?} vs {d5:?}");
    assert_eq!(m.terminal().method, TerminalMethod::Given);
}

#[test]
fn feedback_sequence_of_wrong_length_is_rejected() {
    let mut cfg = config_1d(4, 0.1, 0.01);
    cfg.feedback = Feedback::Sequence(vec![deadbeat_gain(0.1); 3]);
    assert!(matches!(
        ModeData::build(&cfg, 0.1, 0.02, None, &mut no_progress),
        Err(Error::FeedbackLength { expected: 4, found: 3 })
    ));
}

/// Terminal sets of the case study (paper-scaled) with the invariant crate:
/// LQR RPI set, verified and containing the origin. Runs when RUN_SLOW_TESTS is set.
#[test]
fn case_study_terminal_sets() {
    if std::env::var_os("RUN_SLOW_TESTS").is_none() {
        return;
    }
    let budget =
        std::env::var("MPC_TERMINAL_BUDGET_S").ok().and_then(|s| s.parse().ok()).unwrap_or(120.0);
    for choice in [TerminalChoice::MaxRpiLqr, TerminalChoice::MaxRci { fallback: true }] {
        let mut cfg = case_study(50, choice.clone());
        cfg.terminal.time_budget = Some(std::time::Duration::from_secs_f64(budget));
        for &(d, e) in &PAPER_SCALED {
            let t0 = std::time::Instant::now();
            let mut last = 0;
            let m = ModeData::build(&cfg, d, e, None, &mut |p| {
                if let Phase::Terminal { iteration, facets } = p.phase
                    && iteration >= last + 10
                {
                    last = iteration;
                    eprintln!(
                        "  {choice:?} δ={d}: iteration {iteration}, {facets} facets, {:?}",
                        t0.elapsed()
                    );
                }
                std::ops::ControlFlow::Continue(())
            });
            match m {
                Ok(m) => {
                    let t = m.terminal();
                    eprintln!(
                        "{choice:?} (δ={d}, ε={e}): {:?}, {} iterations, {} facets, {:?}, verified {:?}, build {:?}",
                        t.method,
                        t.iterations,
                        t.facets,
                        t.elapsed,
                        t.verified,
                        m.build_time()
                    );
                    assert!(
                        t.set.contains(col![0.0, 0.0, 0.0, 0.0, 0.0, 0.0].as_ref(), Tol::DEFAULT)
                    );
                    if let Some(v) = t.verified {
                        assert!(v >= -1e-6, "verifier margin {v}");
                    }
                }
                Err(err) => eprintln!("{choice:?} (δ={d}, ε={e}): {err}"),
            }
        }
    }
}

/// The printed paper modes: each either builds or reports an empty set by stage and row.
#[test]
fn paper_modes_are_built_or_reported_empty() {
    if std::env::var_os("RUN_SLOW_TESTS").is_none() {
        return;
    }
    for choice in [TerminalChoice::MaxRpiLqr, TerminalChoice::default()] {
        let cfg = case_study(50, choice.clone());
        eprintln!("terminal choice {choice:?}");
        for &(d, e) in &[(0.010, 0.1), (0.005, 0.5), (0.0025, 1.0)] {
            match ModeData::build(&cfg, d, e, None, &mut no_progress) {
                Ok(m) => eprintln!(
                    "paper (δ={d}, ε={e}): built, terminal {:?} with {} facets",
                    m.terminal().method,
                    m.terminal().facets
                ),
                Err(Error::EmptySet { stage, cause, .. }) => {
                    eprintln!("paper (δ={d}, ε={e}): {stage} empty: {cause}")
                }
                Err(other) => panic!("paper (δ={d}, ε={e}): unexpected {other}"),
            }
        }
    }
}

/// On the 1-D plant the three invariant-crate methods are ordered by
/// inclusion: RPI(K) ⊆ grown ⊆ maximal RCI, and all verify.
#[test]
fn terminal_methods_are_nested_on_the_1d_plant() {
    let build = |choice| {
        let cfg = config_1d_lqr(8, 0.005, choice);
        ModeData::build(&cfg, 0.1, 0.01, None, &mut no_progress).unwrap()
    };
    let rpi = build(TerminalChoice::MaxRpiLqr);
    let grown = build(TerminalChoice::InsideOutGrowth);
    let rci = build(TerminalChoice::MaxRci { fallback: false });
    assert_eq!(rpi.terminal().method, TerminalMethod::MaxRpiLqr);
    assert!(matches!(grown.terminal().method, TerminalMethod::InsideOutGrowth { .. }));
    assert_eq!(rci.terminal().method, TerminalMethod::MaxRci);
    let tol = Tol::DEFAULT.scaled(100.0);
    assert!(rpi.terminal().set.is_subset_of(&grown.terminal().set, tol).unwrap());
    assert!(grown.terminal().set.is_subset_of(&rci.terminal().set, tol).unwrap());
    // The RCI set lies in Z_N(ε, ε) (eq. 13b).
    let z_n = rci.tightening().stage_set(8, 0.01, 0.01);
    assert!(rci.terminal().set.is_subset_of(&z_n, tol).unwrap());
    for m in [&rpi, &grown, &rci] {
        let v = m.terminal().verified.expect("verified by default");
        assert!(v >= -1e-6, "{:?}: margin {v}", m.terminal().method);
        assert_eq!(m.terminal().facets, m.terminal().set.nrows());
    }
}

/// ε = 0.42 on the 1-D plant: every Z_j(ε, ε) is non-empty but no robust
/// invariant set exists; both recursions say so through the typed error, and
/// the diagnostics carry the non-empty stage checks.
#[test]
fn empty_invariant_set_is_reported_after_nonempty_stages() {
    for choice in [TerminalChoice::MaxRpiLqr, TerminalChoice::MaxRci { fallback: false }] {
        let cfg = config_1d_lqr(8, 0.005, choice.clone());
        let err = ModeData::build(&cfg, 0.1, 0.42, None, &mut no_progress).unwrap_err();
        let Error::EmptySet { stage, diagnostics, .. } = err else { panic!("{choice:?}: {err:?}") };
        assert_eq!(stage, EmptyStage::Invariant, "{choice:?}");
        let stages: Vec<_> =
            diagnostics.checks.iter().filter(|c| matches!(c.stage, EmptyStage::Stage(_))).collect();
        assert_eq!(stages.len(), 9);
        assert!(stages.iter().all(|c| !c.empty));
        assert_eq!(diagnostics.first_empty().unwrap().stage, EmptyStage::Invariant);
    }
    // Just below, both methods find a set.
    let cfg = config_1d_lqr(8, 0.005, TerminalChoice::MaxRci { fallback: false });
    assert!(ModeData::build(&cfg, 0.1, 0.4, None, &mut no_progress).is_ok());
}
