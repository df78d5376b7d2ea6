//! A dense dual active-set QP solver with recursive $LDL^\top$ updates.
//!
//! This module owns [`DualActiveSet`], a [`QpSolver`] for the strictly convex
//! QPs of this crate,
//! $\min_x \tfrac12 x^\top H x + f^\top x$ s.t. $G x \le h$, $H \succ 0$.
//!
//! # Algorithm
//! With the Cholesky factor $H = L L^\top$ and $u = L^\top x + L^{-1} f$ the
//! QP becomes the least-distance problem
//! $\min_u \tfrac12\|u\|^2$ s.t. $M u \le d$ with $M = G L^{-\top}$ and
//! $d = h + M L^{-1} f$ (rows of $M$ scaled to unit norm, $d$ with them).
//! Its dual is $\min_{\lambda \ge 0} \tfrac12 \lambda^\top M M^\top \lambda +
//! d^\top \lambda$. The solver keeps a working set $\mathcal A$ with linearly
//! independent rows, the factorization $M_{\mathcal A} M_{\mathcal A}^\top =
//! \bar L D \bar L^\top$ and a dual-feasible $\lambda \ge 0$, as in the
//! dual active-set method of Arnström, Bemporad and Axehill (DAQP, 2022),
//! itself a descendant of Goldfarb and Idnani (1983):
//!
//! 1. $\lambda^\star = -(M_{\mathcal A} M_{\mathcal A}^\top)^{-1} d_{\mathcal A}$.
//! 2. If some $\lambda^\star_i < 0$: step from $\lambda$ towards $\lambda^\star$
//!    until a multiplier reaches zero and drop that row (a rank-one update of
//!    the trailing block of $\bar L D \bar L^\top$).
//! 3. Otherwise $\lambda = \lambda^\star$, $u = -M_{\mathcal A}^\top\lambda$; if
//!    the most violated row $j$ of $M u \le d$ is violated by less than the
//!    tolerance, $u$ is optimal. Else add $j$ (one forward substitution). If
//!    $M_j$ depends linearly on $M_{\mathcal A}$, $M_j^\top = M_{\mathcal A}^\top p$,
//!    the dual is improved along $(\Delta\lambda_j, \Delta\lambda_{\mathcal A}) =
//!    (1, -p)$, which leaves $M^\top\lambda$ unchanged: if $p \le 0$ this
//!    direction is a Farkas certificate ($\Delta\lambda \ge 0$,
//!    $M^\top\Delta\lambda = 0$, $d^\top\Delta\lambda < 0$) and the QP is
//!    infeasible; otherwise step until a multiplier of $\mathcal A$ reaches
//!    zero, drop it, and add $j$.
//!
//! A solve starts from the working set of the previous solve (warm start),
//! with $\lambda = 0$, which is dual feasible for any working set. Each
//! iteration costs $O(|\mathcal A|^2 + r\,n)$ for $r$ rows and $n$ variables.
//! An infeasibility verdict is only returned when the certificate checks out
//! numerically; otherwise the status is [`QpStatus::NumericalFailure`].
//!
//! All work arrays are allocated at construction: a solve does not touch
//! the heap except to return the solution vector.

use crate::qp::{QpSolution, QpSolver, QpStatus};
use faer::linalg::solvers::Llt;
use faer::{Col, ColRef, MatRef, Side};
use std::time::{Duration, Instant};

/// Settings of [`DualActiveSet`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DualSettings {
    /// Largest violation of a normalized row of $M u \le d$ accepted at the
    /// optimum (a distance in the $u$ coordinates).
    pub primal_tol: f64,
    /// Multipliers above $-$`dual_tol` count as non-negative.
    pub dual_tol: f64,
    /// A new row whose component orthogonal to the working set has squared
    /// norm below this is treated as linearly dependent.
    pub dependence_tol: f64,
    /// Iteration cap of one solve.
    pub max_iter: usize,
    /// Optional wall-time budget of one solve.
    pub time_budget: Option<Duration>,
    /// Which working set a solve starts from.
    pub warm_start: WarmStart,
}

/// The working set a solve of [`DualActiveSet`] starts from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum WarmStart {
    /// The empty set.
    Cold,
    /// The working set of the previous solve of this solver.
    #[default]
    Previous,
    /// The previous working set shifted by one prediction stage (a row of
    /// stage j becomes the same row of stage j − 1; rows of stage 1 are
    /// dropped, terminal rows kept), which is where the constraints of the
    /// previous plan sit one sampling period later. Available for solvers
    /// built by [`DualActiveSet::for_condensed`]; others use `Previous`.
    Shifted,
}

impl Default for DualSettings {
    fn default() -> Self {
        DualSettings {
            primal_tol: 1e-10,
            dual_tol: 1e-12,
            dependence_tol: 1e-11,
            max_iter: 10_000,
            time_budget: None,
            warm_start: WarmStart::Previous,
        }
    }
}

/// Errors of [`DualActiveSet::new`].
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DualSetupError {
    /// $H$ is not (numerically) positive definite.
    #[error("the Hessian is not positive definite")]
    NotPositiveDefinite,
    /// $H$ or $G$ has a non-finite entry.
    #[error("the QP data has a non-finite entry")]
    NonFinite,
}

/// Why a solve stopped without an optimum (besides infeasibility).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DualStop {
    /// The iteration cap was reached.
    IterationCap,
    /// The time budget ran out.
    TimeBudget,
}

/// $v_0 = V_z \bar z_0$ and $d = d_0 - \varepsilon_k d_g + D_z \bar z_0$.
const NO_SLOT: u32 = u32::MAX;

#[derive(Debug, Clone)]
struct Parametric {
    nz: usize,
    /// V_z = L⁻¹ F_z, row-major n × nz.
    vz: Vec<f64>,
    /// D_z, row-major m × nz.
    dz: Vec<f64>,
    d0: Vec<f64>,
    dg: Vec<f64>,
}

/// The dual active-set solver for one fixed $(H, G)$.
#[derive(Debug, Clone)]
pub struct DualActiveSet {
    n: usize,
    m: usize,
    /// Cholesky factor of H, row-major lower triangle (n × n).
    chol: Vec<f64>,
    /// Rows of M = G L^{-T}, normalized, row-major (m × n).
    rows: Vec<f64>,
    /// 1 / ‖(G L^{-T})_i‖ (0 for rows of G that vanish).
    inv_norm: Vec<f64>,
    zero_row: Vec<bool>,
    settings: DualSettings,
    /// Affine maps of the parameter (z̄_0, ε_k), when built from a CondensedQp.
    param: Option<Parametric>,
    /// Row of the previous stage for each row (`NO_SLOT`: none), when built
    /// from a CondensedQp.
    shift: Vec<u32>,
    /// Scratch for the shifted working set.
    shifted: Vec<usize>,
    // --- workspace ---
    d: Vec<f64>,
    v0: Vec<f64>,
    u: Vec<f64>,
    /// Working set, in factorization order.
    active: Vec<usize>,
    in_active: Vec<bool>,
    /// Multipliers of the working set (same order).
    lam: Vec<f64>,
    lam_star: Vec<f64>,
    /// Unit lower-triangular factor, row-major n × n (rows < |A| used).
    ldl_l: Vec<f64>,
    ldl_d: Vec<f64>,
    tmp: Vec<f64>,
    tmp2: Vec<f64>,
    /// Cached Gram columns M M_iᵀ (r each), filled lazily when row i enters
    /// the working set; `gram_slot[i]` is the column index or `NO_SLOT`.
    gram: Vec<f64>,
    gram_slot: Vec<u32>,
    gram_used: usize,
    gram_capacity: usize,
    mu: Vec<f64>,
    last_iterations: u32,
    last_stop: Option<DualStop>,
}

/// Dot product with four independent accumulators (lets the compiler use
/// SIMD and hides the latency of the additions).
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; 4];
    let chunks = n / 4;
    for c in 0..chunks {
        let i = 4 * c;
        acc[0] += a[i] * b[i];
        acc[1] += a[i + 1] * b[i + 1];
        acc[2] += a[i + 2] * b[i + 2];
        acc[3] += a[i + 3] * b[i + 3];
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for i in 4 * chunks..n {
        s += a[i] * b[i];
    }
    s
}

impl DualActiveSet {
    /// A solver for $\min \tfrac12 x^\top H x + f^\top x$ s.t. $Gx \le h$.
    ///
    /// # Errors
    /// [`DualSetupError::NotPositiveDefinite`] if the Cholesky factorization
    /// of $H$ fails, [`DualSetupError::NonFinite`] for non-finite data.
    ///
    /// # Panics
    /// If $H$ is not square or $G$ has a different number of columns.
    #[track_caller]
    pub fn new(
        h: MatRef<'_, f64>,
        g: MatRef<'_, f64>,
        settings: DualSettings,
    ) -> Result<Self, DualSetupError> {
        let n = h.nrows();
        assert_eq!(h.ncols(), n, "H must be square");
        assert_eq!(g.ncols(), n, "G must have as many columns as H");
        if !h.is_all_finite() || !g.is_all_finite() {
            return Err(DualSetupError::NonFinite);
        }
        let m = g.nrows();
        let llt: Llt<f64> = h.llt(Side::Lower).map_err(|_| DualSetupError::NotPositiveDefinite)?;
        let lf = llt.L();
        let mut chol = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..=i {
                chol[i * n + j] = lf[(i, j)];
            }
        }
        // M = G L^{-T}: row i solves L m_i = g_i (forward substitution).
        let mut rows = vec![0.0; m * n];
        let mut inv_norm = vec![0.0; m];
        let mut zero_row = vec![false; m];
        for i in 0..m {
            let r = &mut rows[i * n..(i + 1) * n];
            for k in 0..n {
                r[k] = g[(i, k)];
            }
            forward(&chol, n, r);
            let norm = dot(r, r).sqrt();
            if !(norm.is_finite()) {
                return Err(DualSetupError::NonFinite);
            }
            if norm <= 1e-14 {
                zero_row[i] = true;
                r.iter_mut().for_each(|v| *v = 0.0);
            } else {
                inv_norm[i] = 1.0 / norm;
                r.iter_mut().for_each(|v| *v /= norm);
            }
        }
        // Gram columns for up to 4n distinct working-set rows (a few MB for the
        // case study), preallocated so that solves never allocate.
        let gram_capacity = m.min(4 * n);
        Ok(DualActiveSet {
            n,
            m,
            chol,
            rows,
            inv_norm,
            zero_row,
            settings,
            param: None,
            shift: Vec::new(),
            shifted: Vec::with_capacity(n),
            d: vec![0.0; m],
            v0: vec![0.0; n],
            u: vec![0.0; n],
            active: Vec::with_capacity(n),
            in_active: vec![false; m],
            lam: Vec::with_capacity(n),
            lam_star: vec![0.0; n],
            ldl_l: vec![0.0; n * n],
            ldl_d: vec![0.0; n],
            tmp: vec![0.0; n.max(1)],
            tmp2: vec![0.0; n.max(1)],
            gram: vec![0.0; m * gram_capacity],
            gram_slot: vec![NO_SLOT; m],
            gram_used: 0,
            gram_capacity,
            mu: vec![0.0; m],
            last_iterations: 0,
            last_stop: None,
        })
    }

    /// A solver for the QP of `qp` that also holds its affine maps, so that
    /// [`QpSolver::solve_parametric`] forms the least-distance data straight
    /// from $(\bar z_0, \varepsilon_k)$ in $O(r(n+m+1))$ operations, without
    /// forming $f$ and $h$.
    ///
    /// # Errors
    /// As [`DualActiveSet::new`].
    pub fn for_condensed(
        qp: &crate::CondensedQp,
        settings: DualSettings,
    ) -> Result<Self, DualSetupError> {
        let mut s = DualActiveSet::new(qp.hessian(), qp.constraint_matrix(), settings)?;
        let maps = qp.affine_maps();
        let (n, m, nz) = (s.n, s.m, maps.f_z.ncols());
        // V_z = L⁻¹ F_z, column by column.
        let mut vz = vec![0.0; n * nz];
        let mut col = vec![0.0; n];
        for c in 0..nz {
            for r in 0..n {
                col[r] = maps.f_z[(r, c)];
            }
            forward(&s.chol, n, &mut col);
            for r in 0..n {
                vz[r * nz + c] = col[r];
            }
        }
        // D_z = M̃ V_z − diag(ν⁻¹) G_z (raw rows for vanishing ones).
        let mut dz = vec![0.0; m * nz];
        let mut d0 = vec![0.0; m];
        let mut dg = vec![0.0; m];
        for i in 0..m {
            let (scale, mi) = if s.zero_row[i] {
                (1.0, None)
            } else {
                (s.inv_norm[i], Some(&s.rows[i * n..(i + 1) * n]))
            };
            d0[i] = maps.h0[i] * scale;
            dg[i] = maps.hg[i] * scale;
            for c in 0..nz {
                let mut v = -maps.g_z[(i, c)] * scale;
                if let Some(mi) = mi {
                    for r in 0..n {
                        v += mi[r] * vz[r * nz + c];
                    }
                }
                dz[i * nz + c] = v;
            }
        }
        if !(vz.iter().chain(&dz).chain(&d0).chain(&dg).all(|v| v.is_finite())) {
            return Err(DualSetupError::NonFinite);
        }
        s.param = Some(Parametric { nz, vz, dz, d0, dg });
        // Stage layout: rows of stage j = 1..N come in blocks of equal size,
        // then the terminal rows (stage N + 1).
        let stages = qp.row_stage();
        let horizon = qp.horizon();
        let block = qp.n_stage_rows().checked_div(horizon).unwrap_or(0);
        s.shift = (0..m)
            .map(|r| match stages[r] {
                j if j >= 2 && j <= horizon && r >= block => (r - block) as u32,
                j if j > horizon => r as u32,
                _ => NO_SLOT,
            })
            .collect();
        Ok(s)
    }

    /// The settings.
    pub fn settings(&self) -> &DualSettings {
        &self.settings
    }

    /// Changes the settings (e.g. the iteration cap) between solves.
    pub fn set_settings(&mut self, s: DualSettings) {
        self.settings = s;
    }

    /// The working set of the last solve (row indices of $G$); at an optimum
    /// these are the active constraints.
    pub fn working_set(&self) -> &[usize] {
        &self.active
    }

    /// Why the last solve stopped early, if it did.
    pub fn last_stop(&self) -> Option<DualStop> {
        self.last_stop
    }

    /// Forgets the working set, so that the next solve starts cold.
    pub fn clear_working_set(&mut self) {
        for &i in &self.active {
            self.in_active[i] = false;
        }
        self.active.clear();
        self.lam.clear();
    }

    /// Replaces the working set by `rows` (e.g. the shifted working set of
    /// the previous step); dependent or out-of-range rows are skipped.
    pub fn set_working_set(&mut self, rows: &[usize]) {
        self.clear_working_set();
        for &r in rows {
            if r < self.m && !self.zero_row[r] && !self.in_active[r] && self.try_append(r) {
                self.lam.push(0.0);
            }
        }
    }

    /// Replaces the working set by its one-stage shift (see [`WarmStart::Shifted`]),
    /// without allocating.
    fn shift_working_set(&mut self) {
        if self.shift.is_empty() {
            return;
        }
        self.shifted.clear();
        for &r in &self.active {
            let t = self.shift[r];
            if t != NO_SLOT {
                self.shifted.push(t as usize);
            }
        }
        let rows = std::mem::take(&mut self.shifted);
        self.set_working_set(&rows);
        self.shifted = rows;
    }

    /// Appends row `j` to the factorization if it is independent of the
    /// working set; returns false (and leaves `tmp` = L⁻¹ M_A M_jᵀ scaled)
    /// when it is dependent.
    fn try_append(&mut self, j: usize) -> bool {
        let n = self.n;
        let k = self.active.len();
        if k >= n {
            // n independent rows already span the space: j is dependent.
            self.dependent_direction(j);
            return false;
        }
        let mj = &self.rows[j * n..(j + 1) * n];
        // y = M_A M_jᵀ, then w = L̄⁻¹ y.
        for (p, &i) in self.active.iter().enumerate() {
            self.tmp[p] = dot(&self.rows[i * n..(i + 1) * n], mj);
        }
        for p in 0..k {
            let mut s = self.tmp[p];
            let lrow = &self.ldl_l[p * n..p * n + p];
            for q in 0..p {
                s -= lrow[q] * self.tmp[q];
            }
            self.tmp[p] = s;
        }
        // δ = ‖M_j‖² − Σ w_p² / D_p, with ‖M_j‖ = 1.
        let mut delta = 1.0;
        for p in 0..k {
            delta -= self.tmp[p] * self.tmp[p] / self.ldl_d[p];
        }
        if delta <= self.settings.dependence_tol {
            // p solves L̄ᵀ p = D⁻¹ w.
            for q in 0..k {
                self.tmp2[q] = self.tmp[q] / self.ldl_d[q];
            }
            back_unit_transposed(&self.ldl_l, n, k, &mut self.tmp2[..k]);
            return false;
        }
        for p in 0..k {
            self.ldl_l[k * n + p] = self.tmp[p] / self.ldl_d[p];
        }
        self.ldl_d[k] = delta;
        self.active.push(j);
        self.in_active[j] = true;
        self.cache_gram(j);
        true
    }

    /// For `k = n`: p with M_jᵀ = M_Aᵀ p (M_A square and invertible), in tmp2.
    fn dependent_direction(&mut self, j: usize) {
        let n = self.n;
        let k = self.active.len();
        let mj = &self.rows[j * n..(j + 1) * n];
        for (p, &i) in self.active.iter().enumerate() {
            self.tmp[p] = dot(&self.rows[i * n..(i + 1) * n], mj);
        }
        // (M_A M_Aᵀ) p = M_A M_jᵀ.
        for p in 0..k {
            let mut s = self.tmp[p];
            for q in 0..p {
                s -= self.ldl_l[p * n + q] * self.tmp[q];
            }
            self.tmp[p] = s;
        }
        for q in 0..k {
            self.tmp2[q] = self.tmp[q] / self.ldl_d[q];
        }
        back_unit_transposed(&self.ldl_l, n, k, &mut self.tmp2[..k]);
    }

    /// Removes the working-set entry at position `pos`.
    fn remove(&mut self, pos: usize) {
        let n = self.n;
        let k = self.active.len();
        let row = self.active.remove(pos);
        self.in_active[row] = false;
        self.lam.remove(pos);
        let alpha0 = self.ldl_d[pos];
        // v = column `pos` of L̄ below the diagonal; shift rows up, drop the column.
        for r in pos + 1..k {
            self.tmp[r - pos - 1] = self.ldl_l[r * n + pos];
        }
        for r in pos + 1..k {
            let (dst, src) = ((r - 1) * n, r * n);
            for c in 0..pos {
                self.ldl_l[dst + c] = self.ldl_l[src + c];
            }
            for c in pos + 1..r {
                self.ldl_l[dst + c - 1] = self.ldl_l[src + c];
            }
            self.ldl_d[r - 1] = self.ldl_d[r];
        }
        // Trailing block (rows/cols pos..k-1 in the new numbering) += α v vᵀ.
        let t = k - 1 - pos;
        let mut alpha = alpha0;
        for jj in 0..t {
            let j = pos + jj;
            let pj = self.tmp[jj];
            let dj = self.ldl_d[j];
            let dnew = dj + alpha * pj * pj;
            let beta = pj * alpha / dnew;
            alpha *= dj / dnew;
            self.ldl_d[j] = dnew;
            for rr in jj + 1..t {
                let r = pos + rr;
                self.tmp[rr] -= pj * self.ldl_l[r * n + j];
                self.ldl_l[r * n + j] += beta * self.tmp[rr];
            }
        }
    }

    /// λ* = −(M_A M_Aᵀ)⁻¹ d_A into `lam_star`.
    fn stationary_multipliers(&mut self) {
        let n = self.n;
        let k = self.active.len();
        for (p, &i) in self.active.iter().enumerate() {
            self.lam_star[p] = -self.d[i];
        }
        for p in 0..k {
            let mut s = self.lam_star[p];
            for q in 0..p {
                s -= self.ldl_l[p * n + q] * self.lam_star[q];
            }
            self.lam_star[p] = s;
        }
        for p in 0..k {
            self.lam_star[p] /= self.ldl_d[p];
        }
        back_unit_transposed(&self.ldl_l, n, k, &mut self.lam_star[..k]);
    }

    /// Solves the least-distance problem for the current `d`. Returns the
    /// status; on success `u` holds the minimizer.
    fn solve_ldp(&mut self, start: Instant) -> QpStatus {
        let n = self.n;
        self.last_stop = None;
        for i in 0..self.m {
            if self.zero_row[i] && self.d[i] < -self.settings.primal_tol {
                return QpStatus::Infeasible;
            }
        }
        match self.settings.warm_start {
            WarmStart::Cold => self.clear_working_set(),
            WarmStart::Previous => {}
            WarmStart::Shifted => self.shift_working_set(),
        }
        for l in self.lam.iter_mut() {
            *l = 0.0;
        }
        let mut pending: Option<(usize, f64)> = None;
        let mut iter = 0u32;
        loop {
            iter += 1;
            self.last_iterations = iter;
            if iter as usize > self.settings.max_iter {
                self.last_stop = Some(DualStop::IterationCap);
                return QpStatus::NumericalFailure;
            }
            if let Some(b) = self.settings.time_budget
                && iter.is_multiple_of(8)
                && start.elapsed() > b
            {
                self.last_stop = Some(DualStop::TimeBudget);
                return QpStatus::NumericalFailure;
            }
            if let Some((j, lam_j)) = pending.take() {
                if self.try_append(j) {
                    self.lam.push(lam_j);
                    continue;
                }
                match self.dependent_step(j, lam_j) {
                    Some(next) => {
                        pending = Some(next);
                        continue;
                    }
                    None => return self.certify_infeasible(j),
                }
            }
            let k = self.active.len();
            self.stationary_multipliers();
            // Blocking multiplier when stepping from λ to λ*.
            let mut tau = f64::INFINITY;
            let mut block = None;
            for p in 0..k {
                let ls = self.lam_star[p];
                if ls < -self.settings.dual_tol {
                    let l = self.lam[p];
                    let t = l / (l - ls);
                    if t < tau {
                        tau = t;
                        block = Some(p);
                    }
                }
            }
            if let Some(p) = block {
                for q in 0..k {
                    self.lam[q] += tau * (self.lam_star[q] - self.lam[q]);
                }
                self.remove(p);
                continue;
            }
            for p in 0..k {
                self.lam[p] = self.lam_star[p].max(0.0);
            }
            // u = −M_Aᵀ λ.
            self.u.iter_mut().for_each(|v| *v = 0.0);
            for (p, &i) in self.active.iter().enumerate() {
                let l = self.lam[p];
                if l != 0.0 {
                    let r = &self.rows[i * n..(i + 1) * n];
                    for c in 0..n {
                        self.u[c] -= l * r[c];
                    }
                }
            }
            // Most violated row: s = d − M u with M u = −Σ_p λ_p (M M_pᵀ) when
            // every multiplier's Gram column is cached (O(r·|A|)), else directly
            // (O(r·n)).
            let add = if self.gram_ready() {
                self.slacks_from_gram()
            } else {
                let mut worst = -self.settings.primal_tol;
                let mut add = None;
                for i in 0..self.m {
                    if self.in_active[i] || self.zero_row[i] {
                        continue;
                    }
                    let s = self.d[i] - dot(&self.rows[i * n..(i + 1) * n], &self.u);
                    if s < worst {
                        worst = s;
                        add = Some(i);
                    }
                }
                add
            };
            match add {
                None => return QpStatus::Solved,
                Some(j) => pending = Some((j, 0.0)),
            }
        }
    }

    /// Caches the Gram column of row `i` if there is room.
    fn cache_gram(&mut self, i: usize) {
        if self.gram_slot[i] != NO_SLOT || self.gram_used >= self.gram_capacity {
            return;
        }
        let n = self.n;
        let slot = self.gram_used;
        self.gram_used += 1;
        self.gram_slot[i] = slot as u32;
        let (m, mi) = (self.m, &self.rows[i * n..(i + 1) * n]);
        let col = &mut self.gram[slot * m..(slot + 1) * m];
        for r in 0..m {
            col[r] = dot(&self.rows[r * n..(r + 1) * n], mi);
        }
    }

    /// Whether every working-set row has a cached Gram column.
    fn gram_ready(&self) -> bool {
        self.active.iter().all(|&i| self.gram_slot[i] != NO_SLOT)
    }

    /// The most violated row from the cached Gram columns.
    fn slacks_from_gram(&mut self) -> Option<usize> {
        let m = self.m;
        self.mu.copy_from_slice(&self.d);
        for (p, &i) in self.active.iter().enumerate() {
            let l = self.lam[p];
            if l != 0.0 {
                let slot = self.gram_slot[i] as usize;
                let col = &self.gram[slot * m..(slot + 1) * m];
                for r in 0..m {
                    self.mu[r] += l * col[r];
                }
            }
        }
        let mut worst = -self.settings.primal_tol;
        let mut add = None;
        for r in 0..m {
            let s = self.mu[r];
            if s < worst && !self.in_active[r] && !self.zero_row[r] {
                worst = s;
                add = Some(r);
            }
        }
        add
    }

    /// Row `j` depends on the working set (p in tmp2): move along (1, −p).
    /// Returns the row to add next with its multiplier, or `None` when the
    /// direction is a certificate of infeasibility.
    fn dependent_step(&mut self, j: usize, lam_j: f64) -> Option<(usize, f64)> {
        let k = self.active.len();
        let mut tau = f64::INFINITY;
        let mut block = None;
        for p in 0..k {
            let pp = self.tmp2[p];
            if pp > self.settings.dual_tol {
                let t = self.lam[p] / pp;
                if t < tau {
                    tau = t;
                    block = Some(p);
                }
            }
        }
        let p = block?;
        for q in 0..k {
            self.lam[q] -= tau * self.tmp2[q];
            if self.lam[q] < 0.0 {
                self.lam[q] = 0.0;
            }
        }
        self.remove(p);
        Some((j, lam_j + tau))
    }

    /// Checks the Farkas certificate y = (e_j, −p) (p ≤ 0 in tmp2) and
    /// returns `Infeasible` when it holds numerically.
    fn certify_infeasible(&mut self, j: usize) -> QpStatus {
        let n = self.n;
        let k = self.active.len();
        // r = Mᵀ y, dᵀy.
        let mut dy = self.d[j];
        self.u.copy_from_slice(&self.rows[j * n..(j + 1) * n]);
        let mut ysum = 1.0;
        for p in 0..k {
            let y = (-self.tmp2[p]).max(0.0);
            ysum += y;
            let i = self.active[p];
            dy += y * self.d[i];
            let r = &self.rows[i * n..(i + 1) * n];
            for c in 0..n {
                self.u[c] += y * r[c];
            }
        }
        let res = dot(&self.u, &self.u).sqrt();
        // Any feasible u would satisfy rᵀu ≤ dᵀy < 0, hence ‖u‖ ≥ |dᵀy| / ‖r‖.
        // Accept the certificate only if that bound is far beyond any sane
        // solution (10⁶ times the size of the data).
        let dscale = 1.0 + self.d.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        if dy < -self.settings.primal_tol * ysum && res * 1e6 * dscale < -dy {
            QpStatus::Infeasible
        } else {
            QpStatus::NumericalFailure
        }
    }

    /// Solves with the least-distance data already formed: `v0 = L⁻¹ f` and
    /// `d` (normalized). Recovers x.
    fn finish(&mut self, start: Instant, out: &mut Col<f64>) -> (QpStatus, f64) {
        let status = self.solve_ldp(start);
        let n = self.n;
        if status != QpStatus::Solved {
            return (status, f64::NAN);
        }
        // x = L⁻ᵀ (u − v0).
        for c in 0..n {
            self.tmp[c] = self.u[c] - self.v0[c];
        }
        backward_transposed(&self.chol, n, &mut self.tmp[..n]);
        for c in 0..n {
            out[c] = self.tmp[c];
        }
        let obj = 0.5 * dot(&self.u, &self.u) - 0.5 * dot(&self.v0, &self.v0);
        (QpStatus::Solved, obj)
    }

    /// Forms the least-distance data from $(f, h)$: $v_0 = L^{-1}f$,
    /// $d_i = (h_i/\nu_i) + M_i v_0$.
    fn form(&mut self, f: ColRef<'_, f64>, h: ColRef<'_, f64>) {
        let n = self.n;
        for c in 0..n {
            self.v0[c] = f[c];
        }
        forward(&self.chol, n, &mut self.v0);
        for i in 0..self.m {
            self.d[i] = if self.zero_row[i] {
                h[i]
            } else {
                h[i] * self.inv_norm[i] + dot(&self.rows[i * n..(i + 1) * n], &self.v0)
            };
        }
    }
}

/// Solves L x = b in place (L lower triangular, row-major n × n).
fn forward(l: &[f64], n: usize, b: &mut [f64]) {
    for i in 0..n {
        let mut s = b[i];
        let row = &l[i * n..i * n + i];
        for k in 0..i {
            s -= row[k] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
}

/// Solves Lᵀ x = b in place (L lower triangular, row-major n × n).
fn backward_transposed(l: &[f64], n: usize, b: &mut [f64]) {
    for i in (0..n).rev() {
        let xi = b[i] / l[i * n + i];
        b[i] = xi;
        let row = &l[i * n..i * n + i];
        for k in 0..i {
            b[k] -= row[k] * xi;
        }
    }
}

/// Solves L̄ᵀ x = b in place for the leading k × k unit lower-triangular block.
fn back_unit_transposed(l: &[f64], n: usize, k: usize, b: &mut [f64]) {
    for i in (0..k).rev() {
        let xi = b[i];
        let row = &l[i * n..i * n + i];
        for q in 0..i {
            b[q] -= row[q] * xi;
        }
    }
}

impl DualActiveSet {
    /// Forms `v0` and `d` from the parameter; false without affine maps.
    fn form_parametric(&mut self, z0: ColRef<'_, f64>, eps_k: f64) -> bool {
        let Some(p) = self.param.as_ref() else { return false };
        let nz = p.nz;
        assert_eq!(z0.nrows(), nz, "z0 has the wrong length");
        for r in 0..self.n {
            let row = &p.vz[r * nz..(r + 1) * nz];
            let mut s = 0.0;
            for c in 0..nz {
                s += row[c] * z0[c];
            }
            self.v0[r] = s;
        }
        for i in 0..self.m {
            let row = &p.dz[i * nz..(i + 1) * nz];
            let mut s = p.d0[i] - eps_k * p.dg[i];
            for c in 0..nz {
                s += row[c] * z0[c];
            }
            self.d[i] = s;
        }
        true
    }
}

impl QpSolver for DualActiveSet {
    fn set_limits(&mut self, max_iter: Option<usize>, time_budget: Option<Duration>) {
        self.settings.max_iter = max_iter.unwrap_or(DualSettings::default().max_iter);
        self.settings.time_budget = time_budget;
    }

    fn solve_parametric(
        &mut self,
        z0: ColRef<'_, f64>,
        eps_k: f64,
        mut u: faer::ColMut<'_, f64>,
    ) -> Option<crate::qp::ParametricSolve> {
        let start = Instant::now();
        if !z0.is_all_finite() || !eps_k.is_finite() {
            return Some(crate::qp::ParametricSolve {
                status: QpStatus::NumericalFailure,
                objective: f64::NAN,
                iterations: 0,
            });
        }
        if !self.form_parametric(z0, eps_k) {
            return None;
        }
        assert_eq!(u.nrows(), self.n, "u has the wrong length");
        let status = self.solve_ldp(start);
        let mut objective = f64::NAN;
        if status == QpStatus::Solved {
            let n = self.n;
            for c in 0..n {
                self.tmp[c] = self.u[c] - self.v0[c];
            }
            backward_transposed(&self.chol, n, &mut self.tmp[..n]);
            for c in 0..n {
                u[c] = self.tmp[c];
            }
            objective = 0.5 * dot(&self.u, &self.u) - 0.5 * dot(&self.v0, &self.v0);
        }
        Some(crate::qp::ParametricSolve { status, objective, iterations: self.last_iterations })
    }

    #[track_caller]
    fn solve(&mut self, f: ColRef<'_, f64>, h: ColRef<'_, f64>) -> QpSolution {
        assert_eq!(f.nrows(), self.n, "f has the wrong length");
        assert_eq!(h.nrows(), self.m, "h has the wrong length");
        let start = Instant::now();
        let mut u = Col::zeros(self.n);
        if !f.is_all_finite() || !h.is_all_finite() {
            return QpSolution {
                status: QpStatus::NumericalFailure,
                u,
                objective: f64::NAN,
                elapsed: start.elapsed(),
                iterations: 0,
            };
        }
        self.form(f, h);
        let (status, objective) = self.finish(start, &mut u);
        QpSolution {
            status,
            u,
            objective,
            elapsed: start.elapsed(),
            iterations: self.last_iterations,
        }
    }
}

#[cfg(test)]
mod tests;
