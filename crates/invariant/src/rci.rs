//! Robust control invariant (RCI) sets by iterating $\mathrm{Pre}$.
//!
//! This module owns the two recursions for the paper's terminal set
//! $\mathcal C(\delta, \varepsilon)$ (eq. 13):
//! [`max_rci`], the outside-in iteration $\Omega \leftarrow \Omega \cap \mathrm{Pre}(\Omega)$
//! from $\mathcal X$, whose iterates are outer bounds until it converges, and
//! [`grow_rci`], the inside-out growth $K \leftarrow \mathcal X \cap \mathrm{Pre}(K)$
//! from an RCI seed, whose every iterate is RCI.

use crate::backward::Backward;
use crate::batch::{self, RowTest};
use crate::bracket::bracket;
use crate::error::{Error, OuterBound, Result, Role};
use crate::options::{Options, Projection, VerifyOptions, over_budget};
use crate::pre::{is_empty_rep, pre_with};
use crate::product::{product_report, product_seed};
use crate::report::{Method, Progress, Report, Restart, Structure, Termination};
use crate::rpi::prepare_constraints;
use crate::structure::decompose;
use crate::system::System;
use crate::verify::verify_rci;
use faer::Col;
use polytope::lp::LpEngine;
use polytope::{LpStatus, Polytope};
use std::ops::ControlFlow;
use std::time::Instant;

#[track_caller]
fn check_dims(sys: &System, x: &Polytope, input: Option<&Polytope>) {
    assert_eq!(x.dim(), sys.dim(), "the constraint set's dimension differs from the system's");
    if let Some(u) = input {
        assert!(sys.ninputs() > 0, "an input set was given for a system without inputs");
        assert_eq!(u.dim(), sys.ninputs(), "the input set's dimension differs from the system's");
    }
}

fn check_input(input: Option<&Polytope>, opts: &Options) -> Result<()> {
    let Some(u) = input else { return Ok(()) };
    let empty = match opts.lp {
        LpEngine::Simplex => is_empty_rep(&u.remove_redundant(opts.tol)?),
        LpEngine::Clarabel => u.is_empty(opts.tol)?,
    };
    if empty {
        return Err(Error::EmptyOperand { role: Role::Input });
    }
    Ok(())
}

/// Tests the rows of `q` against `p`: `(violations, rows of q that cut p)`.
/// An empty `p` maps to [`Error::EmptySet`].
fn cuts(
    p: &Polytope,
    q: &Polytope,
    opts: &Options,
    method: Method,
    iteration: usize,
) -> Result<(f64, Vec<usize>)> {
    let (dirs, rhs) = batch::rows_of(q);
    let tests = match batch::test_rows_with(
        p,
        None,
        dirs.as_ref(),
        &rhs,
        opts.tol,
        opts.parallelism,
        opts.lp,
    ) {
        Err(Error::Lp { status: LpStatus::Infeasible }) => {
            return Err(Error::EmptySet { method, iteration });
        }
        r => r?,
    };
    let residual = tests.iter().map(|t| t.violation()).fold(f64::NEG_INFINITY, f64::max);
    let rows = (0..tests.len()).filter(|&j| matches!(tests[j], RowTest::Violated(_))).collect();
    Ok((residual, rows))
}

fn stop_reason(
    on_progress: &mut impl FnMut(&Progress) -> ControlFlow<()>,
    progress: &Progress,
    opts: &Options,
    start: Instant,
    last: &mut Instant,
) -> Option<Termination> {
    let step = last.elapsed();
    *last = Instant::now();
    if on_progress(progress).is_break() {
        Some(Termination::Stopped)
    } else if progress.iterate >= opts.max_iter {
        Some(Termination::MaxIterations)
    } else if over_budget(opts.time_budget, start.elapsed(), step) {
        Some(Termination::TimeBudget)
    } else {
        None
    }
}

/// The maximal RCI set of `sys` inside `x`, with inputs in `input`
/// ($\mathbb R^m$ when `None`); with [`Options::margin`] $\rho > 0$, the
/// maximal set of the margin recursion: certified RCI, inside the maximal
/// RCI set.
///
/// `on_progress` is called after every iteration; returning
/// [`ControlFlow::Break`] stops the computation.
///
/// # Algorithm
/// Outside-in: $\Omega_0 = \mathcal X$,
/// $\Omega_{k+1} = \Omega_k \cap \mathrm{Pre}(\Omega_k \ominus \rho\mathbb B)$
/// ([`crate::pre`]). With [`Projection::Auto`] (and a bounded lifted set:
/// bounded inputs, or $\mathcal U = \mathbb R^m$ with $B$ of full column
/// rank) the iteration runs on the incremental engine: the lifted set whose
/// projection is $\mathrm{Pre}(\Omega_k)$ is kept with its facet graph from
/// one iteration to the next, only the rows that changed are inserted, and
/// only the facets of $\mathrm{Pre}$ that they create are discovered
/// (`polytope::ops::Shadow`). It has converged when an insertion leaves the
/// lifted set unchanged: $\mathrm{Pre}$ stopped changing, so $\Omega_k$ is a
/// fixed point. The iterate $\Omega_k$ is kept beside the lifted set: its
/// irredundant rows are what [`Progress::facets`] and [`Report::facets`]
/// count, and an empty iterate is reported at its own index. When the
/// engine cannot certify a step (a facet of the lifted set left without
/// neighbours, or an LP without a certified answer) the Fourier–Motzkin
/// path below decides instead, from $\Omega_0$, and says so: its progress
/// and its report carry the [`Restart`] (with the reason), its
/// [`Progress::iterations`] go on counting from the engine's, while
/// [`Progress::iterate`], the report's iterations and facets and the cap
/// [`Options::max_iter`] are those of the restarted run. With [`Projection::FourierMotzkin`] each iteration projects
/// the whole lifted set, tests each row of $\mathrm{Pre}(\Omega_k)$ against
/// $\Omega_k$ by LP and appends the rows that cut; it has converged when no
/// row cuts. Either way every RCI subset of $\mathcal X$ (for $\mathcal W
/// \oplus \rho\mathbb B$) lies in every iterate, so the fixed point is
/// maximal, and every iterate is an outer bound.
///
/// With $\rho > 0$, rows that cut the lifted set by less than $\rho/2$ are
/// not inserted (they change the set by less than the margin): the fixed
/// point is then RCI for $\mathcal W \oplus (\rho/2)\mathbb B$, which the
/// exact verifier confirms, and the recursion stops after finitely many
/// steps (Rungger & Tabuada 2017), where $\rho = 0$ may only converge
/// geometrically.
///
/// Every returned set is checked by [`crate::verify_rci`] (a fresh
/// $\mathrm{Pre}$ of the result, computed independently of the iterations):
/// [`Report::verdict`].
///
/// # Tolerance
/// Convergence is $\Omega_k \subseteq \mathrm{Pre}(\Omega_k)$ up to
/// `opts.tol` (the [`Report::residual`] says by how much). When the iteration
/// converges only geometrically the test passes once the change is below
/// `tol`, and the set is invariant only up to that distance; use a margin,
/// or [`grow_rci`], for a set that is invariant by construction.
///
/// # Errors
/// [`Error::NotConverged`] with the last iterate as an **outer bound** (never
/// invariant) when the iteration cap, the time budget or the callback stops
/// it; [`Error::EmptySet`] when an iterate is empty (no RCI set exists in
/// `x`); [`Error::DisturbanceTooLarge`], [`Error::EmptyOperand`],
/// [`Error::Unbounded`] (for `x`), [`Error::NonFinite`] for a negative or
/// non-finite margin, LP and support failures.
///
/// # Panics
/// On dimension mismatches between `sys`, `x` and `input`.
#[track_caller]
pub fn max_rci(
    sys: &System,
    x: &Polytope,
    input: Option<&Polytope>,
    opts: &Options,
    mut on_progress: impl FnMut(&Progress) -> ControlFlow<()>,
) -> Result<Report> {
    check_dims(sys, x, input);
    let start = Instant::now();
    check_input(input, opts)?;
    if !(opts.margin.is_finite() && opts.margin >= 0.0) {
        return Err(Error::NonFinite { what: "margin", row: 0, col: 0 });
    }
    let omega = prepare_constraints(sys, x, opts)?;
    let mut before = 0usize;
    if opts.exploit_structure {
        let d = decompose(sys, &omega, input);
        let mut solve = |s: &System,
                         x: &Polytope,
                         u: Option<&Polytope>,
                         o: &Options,
                         cb: &mut dyn FnMut(&Progress) -> ControlFlow<()>| {
            max_rci(s, x, u, o, cb)
        };
        if d.is_product() {
            let blocks = d.joined_blocks();
            let cb = &mut on_progress;
            return product_report(sys, &omega, input, &blocks, opts, start, cb, &mut solve);
        }
        if d.blocks.len() >= 2 {
            let mut counted = |p: &Progress| {
                before = p.iterations;
                on_progress(p)
            };
            match product_seed(sys, &omega, input, &d, opts, start, &mut counted, &mut solve) {
                Ok(Some((seed, iterations))) if !is_empty_rep(&seed) => {
                    let mut r = from_start(sys, seed, input, opts, start, &mut |p: &Progress| {
                        on_progress(&Progress {
                            iterations: p.iterations + iterations,
                            ..p.clone()
                        })
                    })?;
                    r.structure = Structure::ProductSeed {
                        blocks: d.blocks.iter().map(|b| b.states.clone()).collect(),
                        coupling_rows: d.coupling_rows,
                    };
                    return Ok(r);
                }
                // No seed (a block unbounded without the coupling rows), or
                // no RCI set: the whole state decides, so that an empty
                // problem is reported at its own first empty iterate.
                Ok(_) | Err(Error::EmptySet { .. }) => {}
                Err(e) => return Err(e),
            }
        }
    }
    from_start(sys, omega, input, opts, start, &mut |p: &Progress| {
        on_progress(&Progress { iterations: p.iterations + before, ..p.clone() })
    })
}

/// [`max_rci`] on the whole state from the irredundant starting set
/// `omega` ($\mathcal X$, or a seed inside it that contains the maximal
/// RCI set), with the exact verdict.
fn from_start(
    sys: &System,
    omega: Polytope,
    input: Option<&Polytope>,
    opts: &Options,
    start: Instant,
    on_progress: &mut impl FnMut(&Progress) -> ControlFlow<()>,
) -> Result<Report> {
    let engine = opts.projection == Projection::Auto && supports_shadow(sys, input);
    let mut done = 0usize;
    let mut report =
        match engine.then(|| outside_in(sys, &omega, input, opts, start, &mut done, on_progress)) {
            // The engine could not certify a step (a facet of the lifted set
            // left without neighbours, an LP without a certified answer): the
            // reference path decides, from the start, and says so.
            Some(Err(Error::Polytope(
                reason @ (polytope::Error::Unbounded | polytope::Error::Lp { .. }),
            ))) => {
                let restart = Restart { after: done, reason };
                max_rci_fm(sys, omega, input, opts, start, Some(restart), on_progress)?
            }
            None => max_rci_fm(sys, omega, input, opts, start, None, on_progress)?,
            Some(r) => r?,
        };
    let vopts = VerifyOptions { tol: opts.tol, ..Default::default() };
    report.verdict = Some(verify_rci(sys, &report.set, input, &vopts)?);
    report.elapsed = start.elapsed();
    Ok(report)
}

/// The maximal RCI set with a margin (certified, inner) and without (the
/// maximal set or an outer bound of it), and the [`crate::Bracket`] between
/// the two.
///
/// Runs [`max_rci`] with `opts` (whose [`Options::margin`] must be positive)
/// for the inner set, then with margin 0 and the same budget for the outer
/// set: its converged set, or its last iterate when it stops
/// ([`Error::NotConverged`]). The report is the inner set's, with
/// [`Report::bracket`] filled (`samples` Monte Carlo points, stream `seed`).
///
/// # Errors
/// Those of [`max_rci`] for the inner run (an inner set that did not converge
/// is [`Error::NotConverged`]); [`Error::NonFinite`] for a margin that is not
/// positive; those of [`crate::bracket`].
///
/// # Panics
/// On dimension mismatches between `sys`, `x` and `input`.
#[track_caller]
pub fn max_rci_bracket(
    sys: &System,
    x: &Polytope,
    input: Option<&Polytope>,
    opts: &Options,
    samples: usize,
    seed: u64,
    mut on_progress: impl FnMut(&Progress) -> ControlFlow<()>,
) -> Result<Report> {
    if opts.margin.is_nan() || opts.margin <= 0.0 {
        return Err(Error::NonFinite { what: "margin", row: 0, col: 0 });
    }
    let start = Instant::now();
    let mut inner = max_rci(sys, x, input, opts, &mut on_progress)?;
    let plain = Options { margin: 0.0, ..*opts };
    let outer = match max_rci(sys, x, input, &plain, &mut on_progress) {
        Ok(r) => r.set,
        Err(Error::NotConverged(o)) => o.outer_bound,
        Err(e) => return Err(e),
    };
    inner.bracket = Some(bracket(&inner.set, &outer, samples, seed, opts.tol)?);
    inner.elapsed = start.elapsed();
    Ok(inner)
}

/// What an outside-in run knows about itself when it ends.
struct RunEnd {
    /// Index of the last iterate.
    k: usize,
    /// Irredundant rows of every iterate.
    facets: Vec<usize>,
    residual: f64,
    start: Instant,
    restart: Option<Restart>,
}

/// The report of an outside-in run that converged at iterate `end.k` (the
/// verdict is the caller's).
fn converged(set: Polytope, end: RunEnd) -> Report {
    Report {
        set,
        termination: Termination::Converged,
        method: Method::OutsideIn,
        iterations: end.k,
        determinedness_index: Some(end.k),
        verdict: None,
        facets: end.facets,
        residual: end.residual,
        elapsed: end.start.elapsed(),
        bracket: None,
        restart: end.restart,
        structure: Structure::Whole,
    }
}

/// The error of an outside-in run stopped at iterate `end.k`: that
/// iterate, an outer bound.
fn not_converged(outer_bound: Polytope, termination: Termination, end: RunEnd) -> Error {
    Error::NotConverged(Box::new(OuterBound {
        outer_bound,
        method: Method::OutsideIn,
        termination,
        iterations: end.k,
        facets: end.facets,
        residual: end.residual,
        elapsed: end.start.elapsed(),
        restart: end.restart,
    }))
}

/// Whether the incremental engine applies: a bounded lifted set (inputs
/// bounded by `input`, or $\mathcal U = \mathbb R^m$ with $B$ of full
/// column rank).
fn supports_shadow(sys: &System, input: Option<&Polytope>) -> bool {
    let (n, m) = (sys.dim(), sys.ninputs());
    m > 0
        && match input {
            Some(_) => n >= 2,
            None => n - m >= 2 && crate::pre::complement(sys.b()).is_some(),
        }
}

/// The outside-in recursion on the incremental engine
/// ([`crate::backward`]), with margin `opts.margin`: iterates until
/// $\mathrm{Pre}$ stops changing. `done` counts the iterations completed
/// (for the report of a restart when the engine gives up). The verdict is
/// left to the caller.
///
/// The engine's step $k$ inserts the rows of $\Omega_{k+1}$ into the lifted
/// set, which becomes $L_{k+1} = M(\Omega_{k+1} \ominus \mathcal W)$; the
/// iterate itself is kept beside it (its irredundant rows are what the
/// progress and the report count), so an emptiness is reported at the
/// first empty iterate: $\Omega_{k+1}$ when it is empty, and
/// $\Omega_{k+2} = \mathcal X \cap \mathrm{Pre}(\Omega_{k+1})$ when only
/// $L_{k+1}$ is.
fn outside_in(
    sys: &System,
    x: &Polytope,
    input: Option<&Polytope>,
    opts: &Options,
    start: Instant,
    done: &mut usize,
    on_progress: &mut impl FnMut(&Progress) -> ControlFlow<()>,
) -> Result<Report> {
    let method = Method::OutsideIn;
    let tol = opts.tol;
    let emptied = |e: Error, k: usize| match e {
        Error::Polytope(polytope::Error::Empty) => Error::EmptySet { method, iteration: k },
        e => e,
    };
    // L_0 empty: Pre(Ω_0) = ∅, so Ω_1 is the first empty iterate.
    let (mut eng, mut fresh) =
        Backward::new(sys, x, input, opts.margin, tol).map_err(|e| emptied(e, 1))?;
    eng.skip = 0.5 * opts.margin;
    let current = |eng: &Backward<'_>| -> Result<Polytope> {
        let pre_rows = eng.pre_rows();
        let n = sys.dim();
        let pre_set = Polytope::new(pre_rows.subcols(0, n).to_owned(), pre_rows.col(n).to_owned())?;
        Ok(x.intersection(&pre_set).remove_redundant(tol)?)
    };
    let mut omega = x.clone();
    let mut facets = vec![omega.nrows()];
    let mut k = 0usize;
    let mut last = Instant::now();
    loop {
        // Ω_{k+1} = X ∩ Pre(Ω_k) = Ω_k ∩ {the new facets of Pre(Ω_k)}.
        let n = sys.dim();
        let rows = (fresh.nrows() > 0)
            .then(|| Polytope::new(fresh.subcols(0, n).to_owned(), fresh.col(n).to_owned()))
            .transpose()?;
        let next = match &rows {
            None => omega.clone(),
            Some(rows) => omega.intersection(rows).remove_redundant(tol)?,
        };
        if is_empty_rep(&next) {
            return Err(Error::EmptySet { method, iteration: k + 1 });
        }
        #[cfg(test)]
        if tests::GIVE_UP_AT.with(|g| g.get()) == Some(k + 1) {
            return Err(Error::Polytope(polytope::Error::Unbounded));
        }
        let (st, emptied_next) = match eng.step(fresh.as_ref()) {
            Ok(st) => (Some(st), false),
            // L_{k+1} is empty: Pre(Ω_{k+1}) = ∅, so Ω_{k+2} is the first
            // empty iterate; Ω_{k+1} is reported first, as the reference
            // path does.
            Err(Error::Polytope(polytope::Error::Empty)) => (None, true),
            Err(e) => return Err(e),
        };
        // The residual: the cut depth of Ω_{k+1}'s new rows in L_k (in Ω_k
        // when the step emptied L).
        let residual = match (&st, &rows) {
            (Some(st), _) => st.depth,
            (None, Some(rows)) => cuts(&omega, rows, opts, method, k)?.0,
            (None, None) => f64::NEG_INFINITY,
        };
        k += 1;
        *done = k;
        omega = next;
        facets.push(omega.nrows());
        let end = |facets: Vec<usize>| RunEnd { k, facets, residual, start, restart: None };
        if let Some(st) = st {
            if st.inserted == 0 {
                // Pre stopped changing: X ∩ Pre is the fixed point (Ω_k
                // itself).
                let fixed = current(&eng).map_err(|e| emptied(e, k))?;
                if is_empty_rep(&fixed) {
                    return Err(Error::EmptySet { method, iteration: k });
                }
                if let Some(f) = facets.last_mut() {
                    *f = fixed.nrows();
                }
                return Ok(converged(fixed, end(facets)));
            }
            fresh = st.fresh;
        }
        let progress = Progress {
            method,
            iterations: k,
            iterate: k,
            facets: omega.nrows(),
            residual,
            elapsed: start.elapsed(),
            restart: None,
        };
        if let Some(termination) = stop_reason(on_progress, &progress, opts, start, &mut last) {
            return Err(not_converged(omega, termination, end(facets)));
        }
        if emptied_next {
            return Err(Error::EmptySet { method, iteration: k + 1 });
        }
    }
}

/// [`max_rci`] with Fourier–Motzkin projections of the whole set in every
/// iteration (the reference path, [`Projection::FourierMotzkin`]), from
/// $\Omega_0$; `restart` says why when it runs after the incremental
/// engine gave up (its progress then counts the engine's iterations in
/// [`Progress::iterations`] and carries the restart).
fn max_rci_fm(
    sys: &System,
    mut omega: Polytope,
    input: Option<&Polytope>,
    opts: &Options,
    start: Instant,
    restart: Option<Restart>,
    on_progress: &mut impl FnMut(&Progress) -> ControlFlow<()>,
) -> Result<Report> {
    let method = Method::OutsideIn;
    let before = restart.as_ref().map_or(0, |r| r.after);
    let mut facets = vec![omega.nrows()];
    let mut k = 0usize;
    let mut last = Instant::now();
    loop {
        let p = if opts.margin > 0.0 {
            // Ω ⊖ ρB: unit rows moved in by ρ.
            let shrunk =
                omega.with_rhs(Col::from_fn(omega.nrows(), |i| omega.b()[i] - opts.margin))?;
            pre_with(sys, &shrunk, input, opts.tol, opts.projection)?
        } else {
            pre_with(sys, &omega, input, opts.tol, opts.projection)?
        };
        if is_empty_rep(&p) {
            return Err(Error::EmptySet { method, iteration: k + 1 });
        }
        let (residual, rows) = cuts(&omega, &p, opts, method, k)?;
        let end = |k, facets| RunEnd { k, facets, residual, start, restart: restart.clone() };
        if rows.is_empty() {
            // The caller runs the exact verifier on a fresh Pre.
            return Ok(converged(omega, end(k, facets)));
        }
        let next = batch::append_rows(&omega, &p, &rows)?;
        k += 1;
        omega = next.remove_redundant(opts.tol)?;
        if is_empty_rep(&omega) {
            return Err(Error::EmptySet { method, iteration: k });
        }
        facets.push(omega.nrows());
        let progress = Progress {
            method,
            iterations: before + k,
            iterate: k,
            facets: omega.nrows(),
            residual,
            elapsed: start.elapsed(),
            restart: restart.clone(),
        };
        if let Some(termination) = stop_reason(on_progress, &progress, opts, start, &mut last) {
            return Err(not_converged(omega, termination, end(k, facets)));
        }
    }
}

/// An RCI set of `sys` inside `x` grown from the RCI `seed`, with inputs in
/// `input` ($\mathbb R^m$ when `None`).
///
/// Every iterate is RCI, so the report's set is valid whatever its
/// [`Report::termination`]; `Converged` says that it is also a fixed point.
/// A good seed is the maximal RPI set of a stabilizing feedback
/// ([`crate::max_rpi`]).
///
/// # Algorithm
/// Inside-out: $K_0 = $ `seed`, $K_{k+1} = \mathcal X \cap \mathrm{Pre}(K_k)$.
/// If $K_0 \subseteq \mathcal X \cap \mathrm{Pre}(K_0)$ (checked at the first
/// step), monotonicity of $\mathrm{Pre}$ gives $K_k \subseteq K_{k+1}$ and
/// $K_{k+1} \subseteq \mathcal X \cap \mathrm{Pre}(K_{k+1})$, so every iterate
/// is RCI. It stops when $K_{k+1} \subseteq K_k$ (a fixed point), on the cap,
/// on the time budget or when the callback breaks.
///
/// # Tolerance
/// The seed check and the fixed-point test accept violations up to
/// `opts.tol`.
///
/// # Errors
/// [`Error::SeedNotInvariant`] if the seed is not RCI in `x`;
/// [`Error::EmptyOperand`] for an empty seed or input set;
/// [`Error::DisturbanceTooLarge`], [`Error::Unbounded`] (for `x`), LP and
/// support failures.
///
/// # Panics
/// On dimension mismatches between `sys`, `x`, `input` and `seed`.
#[track_caller]
pub fn grow_rci(
    sys: &System,
    x: &Polytope,
    input: Option<&Polytope>,
    seed: &Polytope,
    opts: &Options,
    mut on_progress: impl FnMut(&Progress) -> ControlFlow<()>,
) -> Result<Report> {
    check_dims(sys, x, input);
    assert_eq!(seed.dim(), sys.dim(), "grow_rci: the seed's dimension differs from the system's");
    let start = Instant::now();
    let method = Method::InsideOut;
    check_input(input, opts)?;
    let x = prepare_constraints(sys, x, opts)?;
    if seed.is_empty(opts.tol)? {
        return Err(Error::EmptyOperand { role: Role::Seed });
    }
    let mut kset = seed.remove_redundant(opts.tol)?;
    let mut facets = vec![kset.nrows()];
    let mut k = 0usize;
    let mut last = Instant::now();
    loop {
        let p = pre_with(sys, &kset, input, opts.tol, opts.projection)?;
        let next = x.intersection(&p);
        if k == 0 {
            // K_0 ⊆ X ∩ Pre(K_0)?
            let (dirs, rhs) = batch::rows_of(&next);
            let tests = batch::test_rows_with(
                &kset,
                None,
                dirs.as_ref(),
                &rhs,
                opts.tol,
                opts.parallelism,
                opts.lp,
            )?;
            if let Some((row, t)) = tests
                .iter()
                .enumerate()
                .filter(|(_, t)| matches!(t, RowTest::Violated(_)))
                .max_by(|a, b| a.1.violation().total_cmp(&b.1.violation()))
            {
                return Err(Error::SeedNotInvariant { row, violation: t.violation() });
            }
        }
        let next = next.remove_redundant(opts.tol)?;
        k += 1;
        // Fixed point: K_{k+1} ⊆ K_k.
        let (residual, grow_rows) = cuts(&next, &kset, opts, method, k)?;
        kset = next;
        facets.push(kset.nrows());
        let report = |termination, facets, kset| Report {
            set: kset,
            termination,
            method,
            iterations: k,
            determinedness_index: (termination == Termination::Converged).then(|| k - 1),
            verdict: None,
            facets,
            residual,
            elapsed: start.elapsed(),
            bracket: None,
            restart: None,
            structure: Structure::Whole,
        };
        if grow_rows.is_empty() {
            return Ok(report(Termination::Converged, facets, kset));
        }
        let progress = Progress {
            method,
            iterations: k,
            iterate: k,
            facets: kset.nrows(),
            residual,
            elapsed: start.elapsed(),
            restart: None,
        };
        if let Some(termination) = stop_reason(&mut on_progress, &progress, opts, start, &mut last)
        {
            return Ok(report(termination, facets, kset));
        }
    }
}

#[cfg(test)]
mod tests;
