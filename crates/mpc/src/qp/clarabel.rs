//! The clarabel backend of [`QpSolver`].
//!
//! This module owns [`ClarabelQp`], one of the two places of the workspace
//! that use clarabel. It poses a [`CondensedQp`] either as is
//! ([`QpForm::Condensed`]: dense $H$ and $G$) or with explicit deviation
//! states ([`QpForm::ExplicitState`]): with $\zeta_j = \Gamma_j U$ the
//! variables are $(\zeta_1, …, \zeta_{N+1}, U)$, the dynamics
//! $\zeta_1 = \hat B(\delta_k) u_0$, $\zeta_{j+1} = \hat A(\delta)\zeta_j +
//! \hat B(\delta) u_j$ are sparse equalities, the cost is block diagonal and
//! each constraint row touches one $\zeta_j$. Both take the same online data
//! $(f, h)$ of the condensed form, so the explicit form is a drop-in backend.
//!
//! # Design
//! Settings: `verbose(false)`, `presolve_enable(false)`,
//! `input_sparse_dropzeros(false)` so that `update_q`/`update_b` re-solves
//! are accepted; when an update is refused the solver is rebuilt.
//! [`QpSolver::set_limits`] sets clarabel's `max_iter` and `time_limit`
//! (`update_settings`); a solve that stops on them reports
//! [`dualqp::Status::MaxIterations`] or [`dualqp::Status::TimeLimit`], also
//! when clarabel's partial-convergence check re-labels the stopped run
//! (as `AlmostDualInfeasible`, say), except that `AlmostSolved` and
//! `AlmostPrimalInfeasible` keep counting as solved and infeasible (as
//! before; the caller's feasibility check still applies). A claimed dual
//! infeasibility (impossible with $H \succ 0$) is otherwise a
//! [`dualqp::Status::NumericalError`].

use crate::condensed::CondensedQp;
use crate::condensed::rate_hessian;
use crate::error::{Error, Result};
use crate::qp::QpSolver;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use dualqp::{Status, Summary};
use faer::{ColMut, ColRef, MatRef};
use std::time::Duration;

/// How [`ClarabelQp`] poses the QP.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum QpForm {
    /// Variables $U$ only; dense $H$, $G$.
    Condensed,
    /// Variables $(\zeta, U)$ with sparse dynamics equalities (the faster
    /// one on the case study, hence the default; see the crate docs).
    #[default]
    ExplicitState,
}

/// A clarabel solver for one [`CondensedQp`].
pub struct ClarabelQp {
    form: QpForm,
    p: CscMatrix<f64>,
    a: CscMatrix<f64>,
    cones: Vec<SupportedConeT<f64>>,
    q: Vec<f64>,
    b: Vec<f64>,
    nv: usize,
    nrows: usize,
    /// Offset of U in the variable vector and of the inequalities in b.
    u_off: usize,
    ineq_off: usize,
    scale: Vec<f64>,
    solver: Option<DefaultSolver<f64>>,
    /// Gap and feasibility tolerance (`None`: clarabel's defaults, 1e-8).
    tol: Option<f64>,
    limits: Limits,
}

/// clarabel's iteration and time limits.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Limits {
    max_iter: u32,
    time_limit: f64,
}

/// The iteration cap used when none is set.
const DEFAULT_MAX_ITER: u32 = 200;

impl Default for Limits {
    fn default() -> Self {
        Limits { max_iter: DEFAULT_MAX_ITER, time_limit: f64::INFINITY }
    }
}

impl std::fmt::Debug for ClarabelQp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ClarabelQp")
            .field("form", &self.form)
            .field("nvars", &self.q.len())
            .field("nrows", &self.b.len())
            .finish()
    }
}

/// The mixed rows of `qp` on $(\zeta_j, u_j)$ in the explicit form's
/// inequality block at `ineq_off` ($\zeta_0$ is no variable: its part is in
/// $h$), as triplets of `at`.
fn mixed_entries(
    qp: &CondensedQp,
    at: &mut Vec<(usize, usize, f64)>,
    ineq_off: usize,
    u_off: usize,
) {
    let (nz, nu) = (qp.nz(), qp.nu());
    let (mixed, stage) = (qp.mixed_normals(), qp.row_stage());
    let rzc = qp.row_normals().nrows();
    for r in rzc..qp.nrows() {
        let j = stage[r];
        for c in 0..nz {
            let v = mixed[(r - rzc, c)];
            if v != 0.0 && j >= 1 {
                at.push((ineq_off + r, (j - 1) * nz + c, v));
            }
        }
        for c in 0..nu {
            let v = mixed[(r - rzc, nz + c)];
            if v != 0.0 {
                at.push((ineq_off + r, u_off + j * nu + c, v));
            }
        }
    }
}

fn settings(tol: Option<f64>, limits: Limits) -> DefaultSettings<f64> {
    let mut b = DefaultSettingsBuilder::default();
    b.verbose(false)
        .presolve_enable(false)
        .input_sparse_dropzeros(false)
        .max_iter(limits.max_iter)
        .time_limit(limits.time_limit);
    if let Some(t) = tol {
        b.tol_gap_abs(t).tol_gap_rel(t).tol_feas(t).tol_ktratio(t.min(1e-6));
    }
    match b.build() {
        Ok(s) => s,
        // The builder only fails on a missing field, and every field has a default.
        Err(_) => unreachable!("static clarabel settings are valid"),
    }
}

/// Triplets (row, col, value) to CSC, summing duplicates.
fn csc(nrows: usize, ncols: usize, mut t: Vec<(usize, usize, f64)>) -> CscMatrix<f64> {
    t.sort_by_key(|&(r, c, _)| (c, r));
    let mut colptr = vec![0usize; ncols + 1];
    let mut rowval = Vec::with_capacity(t.len());
    let mut nzval: Vec<f64> = Vec::with_capacity(t.len());
    let mut last: Option<(usize, usize)> = None;
    for (r, c, v) in t {
        if last == Some((r, c)) {
            if let Some(x) = nzval.last_mut() {
                *x += v;
            }
            continue;
        }
        last = Some((r, c));
        rowval.push(r);
        nzval.push(v);
        colptr[c + 1] += 1;
    }
    for c in 0..ncols {
        colptr[c + 1] += colptr[c];
    }
    CscMatrix::new(nrows, ncols, colptr, rowval, nzval)
}

/// The upper-triangle triplets of the rate cost's Hessian on the inputs
/// $u_j$ at `u_off + j·nu` (the upper triangle of `condensed::rate_hessian`: $4W$ on
/// the diagonal blocks $j < N$, $2W$ on the last, $-2W$ next to them; the
/// linear and constant parts are in $f$ and the constant of the condensed
/// form). Nothing for an all-zero weight.
fn rate_terms(
    pt: &mut Vec<(usize, usize, f64)>,
    rate: MatRef<'_, f64>,
    u_off: usize,
    nu: usize,
    n_h: usize,
) {
    for (row, col, v) in rate_hessian(rate, nu, n_h) {
        if row <= col && v != 0.0 {
            pt.push((u_off + row, u_off + col, v));
        }
    }
}

impl ClarabelQp {
    /// Poses `qp` in the given form.
    ///
    /// # Errors
    /// [`Error::Clarabel`] if clarabel rejects the data.
    pub fn new(qp: &CondensedQp, form: QpForm) -> Result<Self> {
        let nv = qp.nvars();
        let nrows = qp.nrows();
        let mut s = match form {
            QpForm::Condensed => Self::condensed(qp),
            QpForm::ExplicitState => Self::explicit(qp),
        };
        s.nv = nv;
        s.nrows = nrows;
        s.rebuild()?;
        Ok(s)
    }

    /// The same solver with clarabel's gap and feasibility tolerances set to
    /// `tol` (e.g. 1e-10 for a reference solution to compare other solvers
    /// against).
    ///
    /// # Errors
    /// [`Error::Clarabel`] if clarabel rejects the settings.
    pub fn with_tolerance(mut self, tol: f64) -> Result<Self> {
        self.tol = Some(tol);
        self.rebuild()?;
        Ok(self)
    }

    fn condensed(qp: &CondensedQp) -> Self {
        let nv = qp.nvars();
        let h = qp.hessian();
        let mut pt = Vec::new();
        for j in 0..nv {
            for i in 0..=j {
                if h[(i, j)] != 0.0 {
                    pt.push((i, j, h[(i, j)]));
                }
            }
        }
        let g = qp.constraint_matrix();
        let mut at = Vec::new();
        for j in 0..nv {
            for i in 0..g.nrows() {
                if g[(i, j)] != 0.0 {
                    at.push((i, j, g[(i, j)]));
                }
            }
        }
        ClarabelQp {
            form: QpForm::Condensed,
            p: csc(nv, nv, pt),
            a: csc(g.nrows(), nv, at),
            cones: vec![SupportedConeT::NonnegativeConeT(g.nrows())],
            q: vec![0.0; nv],
            b: vec![0.0; g.nrows()],
            nv,
            nrows: g.nrows(),
            u_off: 0,
            ineq_off: 0,
            scale: vec![1.0; g.nrows()],
            solver: None,
            tol: None,
            limits: Limits::default(),
        }
    }

    fn explicit(qp: &CondensedQp) -> Self {
        let nz = qp.nz();
        let nu = qp.nu();
        let n_h = qp.horizon();
        let n_zeta = nz * (n_h + 1);
        let nv = nu * (n_h + 1);
        let ntot = n_zeta + nv;
        let u_off = n_zeta;
        let zeta = |j: usize| (j - 1) * nz; // offset of ζ_j, j = 1..N+1
        let (qt, r) = qp.weights();
        let mut pt = Vec::new();
        for j in 1..=n_h {
            for a in 0..nz {
                for b in a..nz {
                    if qt[(a, b)] != 0.0 {
                        pt.push((zeta(j) + a, zeta(j) + b, 2.0 * qt[(a, b)]));
                    }
                }
            }
        }
        for j in 0..=n_h {
            for a in 0..nu {
                for b in a..nu {
                    if r[(a, b)] != 0.0 {
                        pt.push((u_off + j * nu + a, u_off + j * nu + b, 2.0 * r[(a, b)]));
                    }
                }
            }
        }
        rate_terms(&mut pt, qp.rate_weight(), u_off, nu, n_h);
        let [(_, b_first), (a_mode, b_mode)] = qp.models();
        let mut at = Vec::new();
        // Equalities: ζ_1 − B̂_k u_0 = 0; ζ_{j+1} − Â ζ_j − B̂ u_j = 0.
        for j in 0..=n_h {
            let row0 = j * nz;
            let (bm, a_prev) = if j == 0 { (b_first, None) } else { (b_mode, Some(a_mode)) };
            for i in 0..nz {
                at.push((row0 + i, zeta(j + 1) + i, 1.0));
                for c in 0..nu {
                    if bm[(i, c)] != 0.0 {
                        at.push((row0 + i, u_off + j * nu + c, -bm[(i, c)]));
                    }
                }
                if let Some(a) = a_prev {
                    for c in 0..nz {
                        if a[(i, c)] != 0.0 {
                            at.push((row0 + i, zeta(j) + c, -a[(i, c)]));
                        }
                    }
                }
            }
        }
        let ineq_off = n_zeta;
        let normals = qp.row_normals();
        let stage = qp.row_stage();
        let rzc = normals.nrows();
        for r in 0..rzc {
            for c in 0..nz {
                let v = normals[(r, c)];
                if v != 0.0 {
                    at.push((ineq_off + r, zeta(stage[r]) + c, v));
                }
            }
        }
        mixed_entries(qp, &mut at, ineq_off, u_off);
        let m = n_zeta + qp.nrows();
        ClarabelQp {
            form: QpForm::ExplicitState,
            p: csc(ntot, ntot, pt),
            a: csc(m, ntot, at),
            cones: vec![
                SupportedConeT::ZeroConeT(n_zeta),
                SupportedConeT::NonnegativeConeT(qp.nrows()),
            ],
            q: vec![0.0; ntot],
            b: vec![0.0; m],
            nv,
            nrows: qp.nrows(),
            u_off,
            ineq_off,
            scale: qp.row_scale().iter().copied().collect(),
            solver: None,
            tol: None,
            limits: Limits::default(),
        }
    }

    fn rebuild(&mut self) -> Result<()> {
        self.solver = Some(
            DefaultSolver::new(
                &self.p,
                &self.q,
                &self.a,
                &self.b,
                &self.cones,
                settings(self.tol, self.limits),
            )
            .map_err(|_| Error::Clarabel)?,
        );
        Ok(())
    }

    /// The form in use.
    pub fn form(&self) -> QpForm {
        self.form
    }
}

impl QpSolver for ClarabelQp {
    #[track_caller]
    fn solve(&mut self, f: ColRef<'_, f64>, h: ColRef<'_, f64>, mut x: ColMut<'_, f64>) -> Summary {
        assert_eq!(f.nrows(), self.nv, "f has the wrong length");
        assert_eq!(h.nrows(), self.nrows, "h has the wrong length");
        assert_eq!(x.nrows(), self.nv, "x has the wrong length");
        let fail = |status, iterations| Summary::new(status, iterations, None);
        if !(f.is_all_finite() && h.is_all_finite()) {
            return fail(Status::NumericalError, 0);
        }
        for i in 0..self.nv {
            self.q[self.u_off + i] = f[i];
        }
        for i in 0..self.nrows {
            self.b[self.ineq_off + i] = h[i] * self.scale[i];
        }
        let updated = match self.solver.as_mut() {
            Some(s) => s.update_q(&self.q).is_ok() && s.update_b(&self.b).is_ok(),
            None => false,
        };
        if !updated && self.rebuild().is_err() {
            return fail(Status::NumericalError, 0);
        }
        let Some(solver) = self.solver.as_mut() else {
            return fail(Status::NumericalError, 0);
        };
        solver.solve();
        let sol = &solver.solution;
        let iterations = sol.iterations;
        let status = match sol.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => Status::Solved,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                Status::Infeasible
            }
            SolverStatus::MaxIterations => Status::MaxIterations,
            SolverStatus::MaxTime => Status::TimeLimit,
            // clarabel re-labels a run stopped by a limit with its partial
            // convergence check (e.g. `AlmostDualInfeasible`, impossible
            // with H ≻ 0): the limit is the reason it stopped.
            _ if iterations >= self.limits.max_iter => Status::MaxIterations,
            _ if sol.solve_time > self.limits.time_limit => Status::TimeLimit,
            _ => Status::NumericalError,
        };
        if status != Status::Solved {
            return fail(status, iterations);
        }
        for i in 0..self.nv {
            x[i] = sol.x[self.u_off + i];
        }
        Summary::new(status, iterations, Some(sol.obj_val))
    }

    fn set_limits(&mut self, max_iter: Option<usize>, time_budget: Option<Duration>) {
        let limits = Limits {
            max_iter: max_iter.map_or(DEFAULT_MAX_ITER, |m| u32::try_from(m).unwrap_or(u32::MAX)),
            time_limit: time_budget.map_or(f64::INFINITY, |d| d.as_secs_f64()),
        };
        if limits != self.limits {
            self.limits = limits;
            // Limits may change on a built solver; should clarabel refuse,
            // the solver is rebuilt (and, failing that, dropped: the next
            // solve retries and reports a numerical error).
            let updated = match self.solver.as_mut() {
                Some(s) => s.update_settings(settings(self.tol, limits)).is_ok(),
                None => false,
            };
            if !updated && self.rebuild().is_err() {
                self.solver = None;
            }
        }
    }
}
