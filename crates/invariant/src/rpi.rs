//! The maximal robust positively invariant (RPI) set of a closed loop.
//!
//! This module owns [`max_rpi`]: for $z^+ = A z + w$, $w \in \mathcal W$,
//! the largest set $O_\infty \subseteq \mathcal X$ with
//! $A O_\infty \oplus \mathcal W \subseteq O_\infty$. Under a linear feedback
//! $\kappa(z) = K z$ this is a terminal set satisfying the paper's eq. 13.

use crate::batch::{self, BoxBound, RowTest};
use crate::error::{Error, OuterBound, Result, Role};
use crate::options::{Options, over_budget};
use crate::pre::is_empty_rep;
use crate::product::product_report;
use crate::report::{Method, Progress, Report, Structure, Termination};
use crate::structure::decompose;
use crate::system::System;
use crate::verify::verify_rpi;
use faer::{Col, Mat};
use polytope::Polytope;
use polytope::lp::LpEngine;
use std::ops::ControlFlow;
use std::time::Instant;

/// How many Gilbert–Tan steps between refreshes of the bounding box used to
/// skip LPs.
const BOX_REFRESH: usize = 8;

/// Checks and cleans a constraint set: irredundant, non-empty, bounded, and
/// large enough for the disturbance.
pub(crate) fn prepare_constraints(sys: &System, x: &Polytope, opts: &Options) -> Result<Polytope> {
    let tol = opts.tol;
    if opts.lp == LpEngine::Simplex {
        // Emptiness from the canonical empty set of the redundancy removal,
        // boundedness from support values in ±e_j (dense simplex; no
        // clarabel LP unless a certificate fails).
        let xr = x.remove_redundant(tol)?;
        if is_empty_rep(&xr) {
            return Err(Error::EmptyOperand { role: Role::Constraints });
        }
        let n = x.dim();
        let dirs = Mat::from_fn(n, 2 * n, |i, j| {
            if i == j / 2 { if j % 2 == 0 { 1.0 } else { -1.0 } } else { 0.0 }
        });
        let (h, _) = match xr.support_points(dirs.as_ref()) {
            Err(polytope::Error::Empty) => {
                return Err(Error::EmptyOperand { role: Role::Constraints });
            }
            r => r?,
        };
        if h.contains(&f64::INFINITY) {
            return Err(Error::Unbounded { role: Role::Constraints });
        }
        let xw = xr.pontryagin_difference(sys.w())?;
        if is_empty_rep(&xw.remove_redundant(tol)?) {
            return Err(Error::DisturbanceTooLarge);
        }
        return Ok(xr);
    }
    if x.is_empty(tol)? {
        return Err(Error::EmptyOperand { role: Role::Constraints });
    }
    if !x.is_bounded(tol)? {
        return Err(Error::Unbounded { role: Role::Constraints });
    }
    let xw = x.pontryagin_difference(sys.w())?;
    if xw.is_empty(tol)? {
        return Err(Error::DisturbanceTooLarge);
    }
    Ok(x.remove_redundant(tol)?)
}

/// The maximal RPI set of the closed loop `sys` ($m = 0$, e.g. from
/// [`System::closed_loop`]) inside `x`.
///
/// `on_progress` is called after every step; returning
/// [`ControlFlow::Break`] stops the computation.
///
/// # Algorithm
/// Gilbert and Tan's recursion (Gilbert & Tan 1991; Kolmanovsky & Gilbert
/// 1998): with $\mathcal X = \{z : H z \le h\}$,
/// $O_t = \{z : H A^s z \le h - \sum_{r<s} h_{\mathcal W}((A^r)^\top H^\top),\ s = 0..t\}$.
/// Step $t+1$ tests only the new rows (mapped by $A^{t+1}$) against $O_t$, by
/// a bounding-box bound first and an LP (rayon-parallel) when needed; the
/// non-redundant ones are appended. When every new row is redundant,
/// $O_{t+1} = O_t$, and then $O_t = O_\infty$ (finite determination). The
/// result has its redundant rows removed.
///
/// # Tolerance
/// A new row counts as redundant when $O_t$ exceeds it by at most
/// `opts.tol`; the returned set may then exceed $O_\infty$ by that much.
///
/// # Errors
/// [`Error::EmptyOperand`] / [`Error::Unbounded`] for an empty or unbounded
/// `x`; [`Error::DisturbanceTooLarge`] if $\mathcal X \ominus \mathcal W$ is
/// empty; [`Error::EmptySet`] if an iterate becomes empty (the closed loop
/// has no RPI set in `x`, e.g. it is unstable or the disturbance
/// accumulates beyond `x`); [`Error::NotConverged`] with the last iterate as
/// an outer bound when the iteration cap, the time budget or the callback
/// stops it; LP and support failures.
///
/// # Panics
/// If `sys` has inputs or `x.dim() != sys.dim()`.
#[track_caller]
pub fn max_rpi(
    sys: &System,
    x: &Polytope,
    opts: &Options,
    mut on_progress: impl FnMut(&Progress) -> ControlFlow<()>,
) -> Result<Report> {
    assert_eq!(sys.ninputs(), 0, "max_rpi needs a closed loop: use System::closed_loop");
    assert_eq!(x.dim(), sys.dim(), "max_rpi: the constraint set's dimension differs");
    let start = Instant::now();
    let (tol, method) = (opts.tol, Method::GilbertTan);
    let x = prepare_constraints(sys, x, opts)?;
    if let Some(r) = by_blocks(sys, &x, opts, start, &mut on_progress) {
        return r;
    }
    let k = x.nrows();
    // mt = H A^t (rows, unnormalized); acc[i] = Σ_{s<t} h_W((A^s)ᵀ H_iᵀ).
    let mut mt: Mat<f64> = x.a().to_owned();
    let mut acc = vec![0.0; k];
    let mut set = x.clone();
    let mut facets = vec![set.nrows()];
    let mut bound = BoxBound::of(&set)?;
    let mut residual;
    let mut t = 0usize;
    let mut last = Instant::now();
    loop {
        let (cand, rhs) = next_rows(sys, &x, &mut mt, &mut acc, opts, t)?;
        let tests = match batch::test_rows_with(
            &set,
            Some(&bound),
            cand.as_ref(),
            &rhs,
            tol,
            opts.parallelism,
            opts.lp,
        ) {
            Err(Error::Lp { status: polytope::LpStatus::Infeasible }) => {
                return Err(Error::EmptySet { method, iteration: t });
            }
            r => r?,
        };
        residual = tests.iter().map(|r| r.violation()).fold(f64::NEG_INFINITY, f64::max);
        let new: Vec<usize> =
            (0..rhs.len()).filter(|&j| matches!(tests[j], RowTest::Violated(_))).collect();
        if new.is_empty() {
            return converged(sys, set, facets, t, residual, start, opts);
        }
        set = append_candidates(&set, &cand, &rhs, &new)?;
        t += 1;
        facets.push(set.nrows());
        if t.is_multiple_of(BOX_REFRESH) {
            bound = match BoxBound::of(&set) {
                Err(Error::Polytope(polytope::Error::Empty)) => {
                    return Err(Error::EmptySet { method, iteration: t });
                }
                r => r?,
            };
        }
        let step = last.elapsed();
        last = Instant::now();
        let progress = Progress {
            method,
            iterations: t,
            iterate: t,
            facets: set.nrows(),
            residual,
            elapsed: start.elapsed(),
            restart: None,
        };
        let stop = if on_progress(&progress).is_break() {
            Some(Termination::Stopped)
        } else if t >= opts.max_iter {
            Some(Termination::MaxIterations)
        } else if over_budget(opts.time_budget, start.elapsed(), step) {
            Some(Termination::TimeBudget)
        } else {
            None
        };
        if let Some(termination) = stop {
            let outer = set.remove_redundant(tol)?;
            return Err(Error::NotConverged(Box::new(OuterBound {
                outer_bound: outer,
                method,
                termination,
                iterations: t,
                facets,
                residual,
                elapsed: start.elapsed(),
                restart: None,
            })));
        }
    }
}

/// The maximal RPI set of a block-separable problem as the product of the
/// blocks' maximal RPI sets (`crate::product`); `None` when the problem
/// does not split or [`Options::exploit_structure`] is off. Gilbert–Tan
/// takes no seed, so a problem whose blocks only coupling rows join runs on
/// the whole state.
fn by_blocks(
    sys: &System,
    x: &Polytope,
    opts: &Options,
    start: Instant,
    on_progress: &mut dyn FnMut(&Progress) -> ControlFlow<()>,
) -> Option<Result<Report>> {
    if !opts.exploit_structure {
        return None;
    }
    let d = decompose(sys, x, None);
    if !d.is_product() {
        return None;
    }
    let mut solve =
        |s: &System,
         x: &Polytope,
         _: Option<&Polytope>,
         o: &Options,
         cb: &mut dyn FnMut(&Progress) -> ControlFlow<()>| { max_rpi(s, x, o, cb) };
    let blocks = d.joined_blocks();
    Some(product_report(sys, x, None, &blocks, opts, start, on_progress, &mut solve))
}

/// The candidate rows of Gilbert–Tan step $t + 1$: with $\mathcal X = \{z :
/// H z \le h\}$, the rows $H_i A^{t+1} z \le h_i - \sum_{s \le t}
/// h_{\mathcal W}((A^s)^\top H_i^\top)$, normalized to unit normals, as
/// columns of a matrix with their right-hand sides. Advances `mt` from
/// $H A^t$ to $H A^{t+1}$ and adds $h_{\mathcal W}((A^t)^\top H^\top)$ to the
/// support sums `acc`. A row whose normal vanishes is dropped when it holds
/// ($0 \le$ its right-hand side up to `opts.tol`).
///
/// # Errors
/// [`Error::EmptySet`] (at iteration $t + 1$) when a vanished row is
/// infeasible; support failures.
fn next_rows(
    sys: &System,
    x: &Polytope,
    mt: &mut Mat<f64>,
    acc: &mut [f64],
    opts: &Options,
    t: usize,
) -> Result<(Mat<f64>, Vec<f64>)> {
    let (tol, n, k) = (opts.tol, sys.dim(), x.nrows());
    let h = sys.w().support_many(mt.transpose())?;
    for i in 0..k {
        acc[i] += h[i];
    }
    *mt = &*mt * sys.a();
    let mut cand = Mat::<f64>::zeros(n, k);
    let mut rhs = vec![0.0; k];
    let mut live = 0usize;
    for i in 0..k {
        let d = x.b()[i] - acc[i];
        let norm = mt.row(i).iter().map(|v| v * v).sum::<f64>().sqrt();
        if norm <= polytope::tol::ZERO_ROW {
            // 0·z ≤ d: redundant or infeasible.
            if !tol.le(0.0, d) {
                return Err(Error::EmptySet { method: Method::GilbertTan, iteration: t + 1 });
            }
            continue;
        }
        for j in 0..n {
            cand[(j, live)] = mt[(i, j)] / norm;
        }
        rhs[live] = d / norm;
        live += 1;
    }
    rhs.truncate(live);
    Ok((cand.subcols(0, live).to_owned(), rhs))
}

/// `set` with the candidate rows `new` (columns of `cand`, entries of `rhs`)
/// appended below its rows: $O_{t+1} = O_t \cap \{\text{the violated rows of
/// step } t + 1\}$.
fn append_candidates(
    set: &Polytope,
    cand: &Mat<f64>,
    rhs: &[f64],
    new: &[usize],
) -> Result<Polytope> {
    let (m1, n) = (set.nrows(), set.dim());
    let a = Mat::from_fn(m1 + new.len(), n, |r, j| {
        if r < m1 { set.a()[(r, j)] } else { cand[(j, new[r - m1])] }
    });
    let b = Col::from_fn(m1 + new.len(), |r| if r < m1 { set.b()[r] } else { rhs[new[r - m1]] });
    Ok(Polytope::new(a, b)?)
}

/// The report of a converged Gilbert–Tan recursion, $O_\infty = O_t$ with
/// its redundant rows removed (the last entry of `facets` becomes its row
/// count), its determinedness index $t$ and the exact [`verify_rpi`]
/// verdict.
///
/// # Errors
/// [`Error::EmptySet`] (at iteration `t`) when $O_t$ is empty; LP failures.
fn converged(
    sys: &System,
    set: Polytope,
    mut facets: Vec<usize>,
    t: usize,
    residual: f64,
    start: Instant,
    opts: &Options,
) -> Result<Report> {
    let (tol, method) = (opts.tol, Method::GilbertTan);
    if set.is_empty(tol)? {
        return Err(Error::EmptySet { method, iteration: t });
    }
    let set = set.remove_redundant(tol)?;
    if let Some(last) = facets.last_mut() {
        *last = set.nrows();
    }
    let verdict = verify_rpi(sys.a(), sys.w(), &set, tol)?;
    Ok(Report {
        set,
        termination: Termination::Converged,
        method,
        iterations: t,
        determinedness_index: Some(t),
        verdict: Some(verdict),
        facets,
        residual,
        elapsed: start.elapsed(),
        bracket: None,
        restart: None,
        structure: Structure::Whole,
    })
}
