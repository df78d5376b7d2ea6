//! The certified LP solver of the crate, [`Core`]: $\min_x c^\top x$
//! subject to $A x \le b$ (and equalities) for many objectives over one
//! constraint set, on the vertex simplex of [`super::simplex`], with exact
//! power-of-two scaling, a phase 1 with a Farkas certificate for
//! infeasibility, warm starts across objectives and a re-checked
//! certificate for every answer. [`crate::lp::LpSolver`] runs every LP of
//! the crate through it and uses clarabel only when no certificate could be
//! produced ([`Certified::Failed`]).

use super::simplex::{Outcome, Rows, feasible_rel, maximize, pow2_near};
use crate::kernel::dot;

/// Largest relative error accepted by [`Core`]'s certificate checks, per
/// unit of the size of the numbers each check combines (e.g.
/// `|b_i| + Σ_j |a_ij x_j|` for row `i`): a rounding-level bound that does
/// not depend on other rows or on the magnitude of the data, not a
/// modelling tolerance (those are [`crate::Tol`]s, applied by callers).
pub(crate) const CERT: f64 = 1e-9;

/// Outcome of phase 1 (feasibility) of [`Core`].
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Phase1 {
    /// A point was found; it is the starting point of phase 2.
    Feasible,
    /// A checked Farkas certificate: multipliers `y ≥ 0` on the caller's
    /// rows with `Σ y_i = 1` (over the scaled rows), `Aᵀy ≈ 0` and
    /// `bᵀy = −depth < 0`. `depth` is the smallest uniform violation
    /// `min_x max_i (a_i x − b_i)` in the caller's units (a distance for unit
    /// rows) and `scale = Σ y_i |b_i|` the magnitude of the numbers it
    /// compares (for relative tolerances).
    Infeasible { y: Vec<f64>, depth: f64, scale: f64 },
    /// No certified answer (e.g. the set contains a line).
    Failed,
}

/// A certified LP outcome in the caller's units.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Certified {
    /// Optimal `x` with multipliers `λ ≥ 0` on the caller's rows such that
    /// `c + Aᵀλ = 0` and complementary slackness hold (re-checked).
    Optimal { x: Vec<f64>, value: f64, lambda: Vec<f64> },
    /// Infeasible, with the Farkas multipliers of [`Phase1::Infeasible`].
    Infeasible { y: Vec<f64> },
    /// A feasible point `x` and a ray `d` with `A d ≤ 0`, `cᵀd < 0`
    /// (re-checked).
    Unbounded { x: Vec<f64>, d: Vec<f64> },
    /// No certified answer; callers fall back to clarabel.
    Failed,
}

/// The LP core: $\min c^\top x$ subject to $A x \le b$ (x free) for many
/// objectives over one constraint set.
///
/// - **Scaling.** Rows are scaled by powers of two to a max-abs entry near
///   one (unless already within `[2⁻⁴, 2⁴]`, which keeps unit rows as they
///   are), the right-hand side by a power of two near its max-abs entry
///   and each objective likewise; all exact, so the answers do not depend on
///   the magnitude of the data.
/// - **Phase 1** solves $\min t$ s.t. $a_i x - t \le b_i$, $t \ge -1$ by the
///   vertex simplex [`maximize`] from $(0, t_0)$; it stops at the first
///   vertex with $t < 0$. An optimum $t^\star > 0$ gives a Farkas
///   certificate (its multipliers), re-checked before it is returned.
/// - **Phase 2** starts from the last optimal basis (warm start: a new
///   objective on the same set re-solves from there) or from the phase-1
///   point, and every answer is re-checked: primal feasibility, dual
///   feasibility, the multiplier residual and the duality gap, or the ray.
#[derive(Debug, Clone)]
pub(crate) struct Core {
    n: usize,
    rows: Rows,
    /// For each stored row: the caller's row and the factor (row scale,
    /// with the sign of an equality's mirrored copy) mapping its multiplier
    /// back.
    orig: Vec<(usize, f64)>,
    m_orig: usize,
    sigma: f64,
    /// A caller's row that reads `0 ≤ b_i < 0` (or `0 = b_i ≠ 0`), with `b_i`.
    trivially_infeasible: Option<(usize, f64)>,
    phase1: Option<Phase1>,
    /// The phase-1 point (feasible; interior when the set has one).
    point: Vec<f64>,
    /// Optimal bases of earlier objectives (unit objective, basis).
    warm: Vec<(Vec<f64>, Vec<usize>)>,
}

/// A new objective starts from the optimal basis of an earlier one when
/// their cosine is at least this; otherwise phase 2 starts afresh from the
/// phase-1 point (for unrelated directions, walking from an interior point
/// toward `c` takes fewer pivots than leaving a far-away vertex).
const WARM_COS: f64 = 0.8;
/// Number of earlier optimal bases kept for warm starts.
const WARM_KEEP: usize = 32;

impl Core {
    /// The core over `{x : a_i x ≤ b_i} ∩ {x : e_k x = f_k}` with rows given
    /// row-major; the first `n_eq` rows of `a` are equalities. `None` for a
    /// non-finite entry.
    pub fn new(n: usize, a: &[f64], b: &[f64], n_eq: usize) -> Option<Core> {
        let m = b.len();
        if a.len() != m * n || a.iter().chain(b).any(|v| !v.is_finite()) {
            return None;
        }
        let mut rows = Rows::new(n);
        let mut orig = Vec::with_capacity(m + n_eq);
        let mut trivially_infeasible = None;
        let mut scaled = vec![0.0; n];
        let mut pending: Vec<(usize, f64, f64)> = Vec::with_capacity(m + n_eq);
        for i in 0..m {
            let row = &a[i * n..(i + 1) * n];
            let mx = row.iter().fold(0.0f64, |s, v| s.max(v.abs()));
            if mx == 0.0 {
                let bad = if i < n_eq { b[i] != 0.0 } else { b[i] < 0.0 };
                if bad && trivially_infeasible.is_none() {
                    trivially_infeasible = Some((i, b[i]));
                }
                continue;
            }
            let rho = if (1.0 / 16.0..=16.0).contains(&mx) { 1.0 } else { 1.0 / pow2_near(mx) };
            pending.push((i, rho, 1.0));
            if i < n_eq {
                pending.push((i, rho, -1.0));
            }
        }
        let bmax = pending.iter().fold(0.0f64, |s, &(i, rho, _)| s.max((rho * b[i]).abs()));
        let sigma = if bmax > 0.0 { pow2_near(bmax) } else { 1.0 };
        for &(i, rho, sgn) in &pending {
            for j in 0..n {
                scaled[j] = sgn * rho * a[i * n + j];
            }
            rows.push(&scaled, sgn * rho * b[i] / sigma);
            orig.push((i, sgn * rho));
        }
        Some(Core {
            n,
            rows,
            orig,
            m_orig: m,
            sigma,
            trivially_infeasible,
            phase1: None,
            point: vec![0.0; n],
            warm: Vec::new(),
        })
    }

    /// Phase 1 (cached): is there a point?
    pub fn phase1(&mut self) -> &Phase1 {
        if self.phase1.is_none() {
            let r = self.run_phase1();
            self.phase1 = Some(r);
        }
        self.phase1.as_ref().unwrap_or(&Phase1::Failed)
    }

    fn run_phase1(&mut self) -> Phase1 {
        let (n, m) = (self.n, self.rows.len());
        if let Some((i, b)) = self.trivially_infeasible {
            let mut y = vec![0.0; self.m_orig];
            y[i] = if b < 0.0 { 1.0 } else { -1.0 };
            // A zero row: its "depth" is |b_i| (no point can fix it).
            return Phase1::Infeasible { y, depth: b.abs(), scale: b.abs() };
        }
        if m == 0 {
            return Phase1::Feasible;
        }
        if self.rows.b.iter().all(|&b| b >= 0.0) {
            // The origin is feasible (every set that contains it, e.g. the
            // constraint and invariant sets of the MPC, skips the LP).
            self.point = vec![0.0; n];
            return Phase1::Feasible;
        }
        let mut aux = Rows::new(n + 1);
        let mut r = vec![0.0; n + 1];
        for i in 0..m {
            r[..n].copy_from_slice(self.rows.row(i));
            r[n] = -1.0;
            aux.push(&r, self.rows.b[i]);
        }
        r.fill(0.0);
        r[n] = -1.0;
        aux.push(&r, 1.0);
        let mut x0 = vec![0.0; n + 1];
        x0[n] = self.rows.b.iter().fold(-1.0f64, |s, &b| s.max(-b)) + 0.5;
        let mut c = vec![0.0; n + 1];
        c[n] = -1.0;
        match maximize(&aux, &c, &x0, &[], 0.0) {
            Outcome::Reached { x, .. } => {
                self.point = x[..n].to_vec();
                Phase1::Feasible
            }
            Outcome::Optimal { x, basis, y, .. } => {
                let t = x[n];
                // Rounding-level depth (relative to the rows that define
                // it): the point is feasible up to `CERT`.
                let mut mag = 0.0;
                for (k, &j) in basis.iter().enumerate() {
                    if j < m {
                        let row = self.rows.row(j);
                        let ax: f64 = row.iter().zip(&x).map(|(a, x)| (a * x).abs()).sum();
                        mag += y[k].abs() * (self.rows.b[j].abs() + ax);
                    }
                }
                if t <= CERT * mag {
                    self.point = x[..n].to_vec();
                    return Phase1::Feasible;
                }
                self.farkas(&basis, &y, &x[..n], m).unwrap_or(Phase1::Failed)
            }
            _ => Phase1::Failed,
        }
    }

    /// Checks phase 1's multipliers as a Farkas certificate and maps them
    /// to the caller's rows: `y ≥ 0`, `bᵀy < 0` beyond its own rounding, and
    /// `‖Aᵀy‖₁` so small that no point within a thousand times the phase-1
    /// point's norm (`x`) can be feasible: for feasible `x'`,
    /// `0 ≤ yᵀ(b − A x') ≤ bᵀy + ‖Aᵀy‖₁‖x'‖_∞`.
    fn farkas(&self, basis: &[usize], y: &[f64], x: &[f64], m: usize) -> Option<Phase1> {
        let n = self.n;
        let mut res = vec![0.0; n];
        let (mut sum, mut by, mut babs) = (0.0, 0.0, 0.0);
        for (k, &j) in basis.iter().enumerate() {
            if j >= m {
                // The cap t ≥ −1 cannot be active at t > 0.
                if y[k].abs() > CERT {
                    return None;
                }
                continue;
            }
            if y[k] < -CERT {
                return None;
            }
            let yk = y[k].max(0.0);
            sum += yk;
            by += yk * self.rows.b[j];
            babs += yk * self.rows.b[j].abs();
            for (r, a) in res.iter_mut().zip(self.rows.row(j)) {
                *r += yk * a;
            }
        }
        let res1: f64 = res.iter().map(|v| v.abs()).sum();
        let xn = x.iter().fold(0.0f64, |s, v| s.max(v.abs()));
        let radius_ok = res1 == 0.0 || -by > 1e3 * res1 * (1.0 + xn);
        if !(sum > 0.5 && by < -CERT * babs && radius_ok) {
            return None;
        }
        let mut out = vec![0.0; self.m_orig];
        for (k, &j) in basis.iter().enumerate() {
            if j < m {
                let (i, f) = self.orig[j];
                out[i] += y[k].max(0.0) * f / sum;
            }
        }
        Some(Phase1::Infeasible {
            y: out,
            depth: -by / sum * self.sigma,
            scale: babs / sum * self.sigma,
        })
    }

    /// $\min c^\top x$, certified, warm-started from the previous optimal
    /// basis.
    pub fn minimize(&mut self, c: &[f64]) -> Certified {
        let n = self.n;
        match self.phase1() {
            Phase1::Feasible => {}
            Phase1::Infeasible { y, .. } => return Certified::Infeasible { y: y.clone() },
            Phase1::Failed => return Certified::Failed,
        }
        if c.len() != n || c.iter().any(|v| !v.is_finite()) {
            return Certified::Failed;
        }
        let cmax = c.iter().fold(0.0f64, |s, v| s.max(v.abs()));
        if cmax == 0.0 {
            let x: Vec<f64> = self.point.iter().map(|v| v * self.sigma).collect();
            return Certified::Optimal { x, value: 0.0, lambda: vec![0.0; self.m_orig] };
        }
        let kappa = pow2_near(cmax);
        let cs: Vec<f64> = c.iter().map(|v| -v / kappa).collect();
        let cn = dot(&cs, &cs).sqrt();
        let best = self
            .warm
            .iter()
            .map(|(d, b)| (dot(d, &cs) / cn, b))
            .max_by(|x, y| x.0.total_cmp(&y.0))
            .filter(|(cos, _)| *cos >= WARM_COS)
            .map(|(_, b)| b.as_slice());
        let warm: Vec<&[usize]> = best.into_iter().collect();
        match maximize(&self.rows, &cs, &self.point, &warm, f64::INFINITY) {
            Outcome::Optimal { x, basis, y, .. } => {
                if !self.check_optimal(&cs, &x, &basis, &y) {
                    return Certified::Failed;
                }
                let mut lambda = vec![0.0; self.m_orig];
                for (k, &j) in basis.iter().enumerate() {
                    let (i, f) = self.orig[j];
                    lambda[i] += y[k].max(0.0) * f * kappa;
                }
                let unit: Vec<f64> = cs.iter().map(|v| v / cn).collect();
                if self.warm.len() < WARM_KEEP {
                    self.warm.push((unit, basis));
                } else {
                    let slot = self.rows.len().wrapping_mul(31).wrapping_add(basis[0]) % WARM_KEEP;
                    self.warm[slot] = (unit, basis);
                }
                let x: Vec<f64> = x.iter().map(|v| v * self.sigma).collect();
                let value = dot(c, &x);
                Certified::Optimal { x, value, lambda }
            }
            Outcome::Unbounded { x, d } => {
                let dn = d.iter().fold(0.0f64, |s, v| s.max(v.abs()));
                let ok = dn > 0.0
                    && dot(&cs, &d) > CERT * dn
                    && (0..self.rows.len()).all(|i| self.rows.dot_row(i, &d) <= CERT * dn)
                    && self.primal_ok(&x);
                if !ok {
                    return Certified::Failed;
                }
                Certified::Unbounded { x: x.iter().map(|v| v * self.sigma).collect(), d }
            }
            _ => Certified::Failed,
        }
    }

    fn primal_ok(&self, x: &[f64]) -> bool {
        feasible_rel(&self.rows, x, CERT)
    }

    /// Re-checks an optimal answer of phase 2 (objective `cs`, maximized):
    /// primal feasibility, `y ≥ 0`, `‖A_Bᵀy − cs‖ ≤ CERT (1 + Σ|y|)` (`cs`
    /// and the rows are scaled to size one) and a duality gap
    /// `|csᵀx − b_Bᵀy| ≤ CERT (Σ|cs_j x_j| + Σ|y_k b_k|)`.
    fn check_optimal(&self, cs: &[f64], x: &[f64], basis: &[usize], y: &[f64]) -> bool {
        if !self.primal_ok(x) || y.iter().any(|&v| v < -CERT || !v.is_finite()) {
            return false;
        }
        let mut res = cs.to_vec();
        let (mut ysum, mut by, mut byabs) = (0.0, 0.0, 0.0);
        for (k, &j) in basis.iter().enumerate() {
            for (r, a) in res.iter_mut().zip(self.rows.row(j)) {
                *r -= y[k] * a;
            }
            ysum += y[k].abs();
            by += y[k] * self.rows.b[j];
            byabs += (y[k] * self.rows.b[j]).abs();
        }
        let resn = res.iter().fold(0.0f64, |s, v| s.max(v.abs()));
        let cx = dot(cs, x);
        let cxabs: f64 = cs.iter().zip(x).map(|(c, x)| (c * x).abs()).sum();
        resn <= CERT * (1.0 + ysum) && (cx - by).abs() <= CERT * (cxabs + byabs)
    }
}

#[cfg(test)]
mod tests;
