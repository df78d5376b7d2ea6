//! The mutable solver state: [`Workspace`], its public solves and the dual
//! active-set iteration (the steps of the crate docs). The working-set
//! factorization lives in `factor`, the slack evaluation with its bounds in
//! `slacks`.

use crate::linalg::{axpy, dot, upper_solve, upper_transposed_solve};
use crate::problem::{NO_ROW, Problem};
use crate::settings::{Settings, WarmStart};
use crate::solution::{Solution, Status};
use faer::ColRef;
use std::time::Instant;

mod factor;
mod slacks;
#[cfg(test)]
mod tests;

/// The mutable state of the solver for one [`Problem`]: working set, its
/// $\bar L D \bar L^\top$ factors, the rows $M_q$ of the working set,
/// multipliers, buffers and the [`Solution`]. Everything is allocated by
/// [`Workspace::new`]; a solve does not allocate.
#[derive(Debug, Clone)]
pub struct Workspace {
    problem: u64,
    n: usize,
    m: usize,
    settings: Settings,
    d: Vec<f64>,
    v0: Vec<f64>,
    u: Vec<f64>,
    /// Working set, in factorization order.
    active: Vec<usize>,
    in_active: Vec<bool>,
    /// The row-cache slot of each working-set entry (same order).
    slot: Vec<usize>,
    /// Free slots of the row cache.
    free: Vec<usize>,
    /// Rows $M_q$ of the working set, slot `s` at `s * n..`, each with its
    /// support in `row_len[s]` (entries past it are not read).
    rows: Vec<f64>,
    row_len: Vec<usize>,
    /// Row $M_j$ of the candidate being appended, and its support.
    cand_row: Vec<f64>,
    cand_len: usize,
    /// Multipliers of the working set (same order), least-distance scale.
    lam: Vec<f64>,
    lam_star: Vec<f64>,
    /// Unit lower-triangular factor, row-major n × n (rows < |A| used).
    ldl_l: Vec<f64>,
    ldl_d: Vec<f64>,
    tmp: Vec<f64>,
    tmp2: Vec<f64>,
    shifted: Vec<usize>,
    /// Candidate rows of `load_working_set`.
    cand: Vec<usize>,
    /// The block products $\tilde B_s u$ (staged layout), valid for the
    /// blocks whose `y_stamp` is the current `stamp`.
    y: Vec<f64>,
    y_stamp: Vec<u64>,
    stamp: u64,
    /// Lower bounds on the slacks, offset by `drift` (see
    /// `most_violated`); −∞: unknown.
    slack_lb: Vec<f64>,
    /// The cumulative distance moved by u (an upper bound).
    drift: f64,
    /// u and ‖λ‖₁ at the last bound update.
    u_seen: Vec<f64>,
    l1_seen: f64,
    /// d_r when the bound of row r was recorded.
    d_rec: Vec<f64>,
    /// The rows evaluated by `most_violated`.
    need: Vec<usize>,
    sol: Solution,
}

/// A cap on the iterations counter (`u32`).
fn iter_cap(max_iter: usize) -> u32 {
    u32::try_from(max_iter).unwrap_or(u32::MAX - 1)
}

impl Workspace {
    /// A workspace for `problem`, with every buffer allocated: about
    /// $2n^2 + 6r$ numbers (the factors and rows of a working set of up to
    /// $n$ rows, and per-row slack data), plus the block products of the
    /// staged layout.
    pub fn new(problem: &Problem, settings: Settings) -> Self {
        let (n, m) = (problem.n, problem.m);
        Workspace {
            problem: problem.id,
            n,
            m,
            settings,
            d: vec![0.0; m],
            v0: vec![0.0; n],
            u: vec![0.0; n],
            active: Vec::with_capacity(n),
            in_active: vec![false; m],
            slot: Vec::with_capacity(n),
            free: (0..n).rev().collect(),
            rows: vec![0.0; n * n],
            row_len: vec![0; n],
            cand_row: vec![0.0; n],
            cand_len: 0,
            lam: Vec::with_capacity(n),
            lam_star: vec![0.0; n],
            ldl_l: vec![0.0; n * n],
            ldl_d: vec![0.0; n],
            tmp: vec![0.0; n.max(1)],
            tmp2: vec![0.0; n.max(1)],
            shifted: Vec::with_capacity(n),
            cand: Vec::with_capacity(n),
            y: vec![0.0; problem.rows.ny()],
            y_stamp: vec![0; problem.rows.nblocks()],
            stamp: 0,
            slack_lb: vec![f64::NEG_INFINITY; m],
            drift: 0.0,
            u_seen: vec![0.0; n],
            l1_seen: 0.0,
            d_rec: vec![0.0; m],
            need: Vec::with_capacity(m),
            sol: Solution::new(n),
        }
    }

    /// The settings.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// Changes the settings (e.g. the iteration cap) between solves.
    pub fn set_settings(&mut self, settings: Settings) {
        self.settings = settings;
    }

    /// The solution of the last solve.
    pub fn solution(&self) -> &Solution {
        &self.sol
    }

    /// The current working set (where the next warm start begins).
    pub fn working_set(&self) -> &[usize] {
        &self.active
    }

    /// The heap memory held by this workspace, in bytes.
    pub fn heap_bytes(&self) -> usize {
        let f = std::mem::size_of::<f64>();
        let u = std::mem::size_of::<usize>();
        let floats = self.d.len()
            + self.v0.len()
            + self.u.len()
            + self.rows.len()
            + self.cand_row.len()
            + self.lam.capacity()
            + self.lam_star.len()
            + self.ldl_l.len()
            + self.ldl_d.len()
            + self.tmp.len()
            + self.tmp2.len()
            + self.y.len()
            + self.slack_lb.len()
            + self.u_seen.len()
            + self.d_rec.len()
            + self.sol.x.nrows()
            + self.sol.multipliers.capacity()
            + self.sol.farkas_weights.capacity();
        let idx = self.active.capacity()
            + self.slot.capacity()
            + self.free.capacity()
            + self.row_len.len()
            + self.shifted.capacity()
            + self.cand.capacity()
            + self.need.capacity()
            + self.sol.working_set.capacity()
            + self.sol.farkas_rows.capacity();
        floats * f + idx * u + self.in_active.len() + self.y_stamp.len() * 8
    }

    /// Forgets the working set, so that the next solve starts cold.
    pub fn clear_working_set(&mut self) {
        for &i in &self.active {
            self.in_active[i] = false;
        }
        self.active.clear();
        self.lam.clear();
        self.free.append(&mut self.slot);
    }

    /// Replaces the working set by `rows`; dependent, vanishing, repeated or
    /// out-of-range rows are skipped. The next solve starts from it (with
    /// [`WarmStart::Previous`]; [`WarmStart::Shifted`] shifts it first,
    /// [`WarmStart::Cold`] ignores it). Typical use: the final working set of
    /// a problem with the same rows and nearby data, so that the next solve
    /// takes a few iterations instead of a cold start's many. Costs one
    /// factorization, $O(|\mathcal A|^2 n + |\mathcal A|^3)$ (bit for bit the
    /// factors that appending the rows one by one gives), and allocates
    /// nothing.
    ///
    /// # Panics
    /// If this workspace was made for another problem.
    #[track_caller]
    pub fn set_working_set(&mut self, problem: &Problem, rows: &[usize]) {
        self.check(problem);
        self.load_working_set(problem, rows);
    }

    #[track_caller]
    fn check(&self, p: &Problem) {
        assert!(
            p.id == self.problem && p.n == self.n && p.m == self.m,
            "workspace made for another problem"
        );
    }

    /// Solves $\min \tfrac12 x^\top H x + f^\top x$ s.t. $Gx \le h$.
    ///
    /// Non-finite `f` or `h` give [`Status::NumericalError`] without an
    /// iteration.
    ///
    /// # Panics
    /// If this workspace was made for another problem, or `f`, `h` have the
    /// wrong length.
    #[track_caller]
    pub fn solve(
        &mut self,
        problem: &Problem,
        f: ColRef<'_, f64>,
        h: ColRef<'_, f64>,
    ) -> &Solution {
        self.check(problem);
        assert_eq!(f.nrows(), self.n, "f has the wrong length");
        assert_eq!(h.nrows(), self.m, "h has the wrong length");
        let start = Instant::now();
        if !f.is_all_finite() || !h.is_all_finite() {
            return self.fail(Status::NumericalError);
        }
        self.form(problem, f, h);
        self.finish(problem, start)
    }

    /// Solves the instance $f(\theta) = f_0 + F\theta$, $h(\theta) = h_0 +
    /// E\theta$ of a parametric problem ([`Problem::with_parameter`]),
    /// forming the least-distance data in $O((r + n)p)$.
    ///
    /// A non-finite `theta` gives [`Status::NumericalError`].
    ///
    /// # Panics
    /// If this workspace was made for another problem, the problem has no
    /// parametric form, or `theta` has the wrong length.
    #[track_caller]
    pub fn solve_parametric(&mut self, problem: &Problem, theta: ColRef<'_, f64>) -> &Solution {
        self.check(problem);
        let Some(par) = problem.param.as_ref() else {
            panic!("the problem has no parametric form (Problem::with_parameter)")
        };
        let np = par.p;
        assert_eq!(theta.nrows(), np, "theta has the wrong length");
        let start = Instant::now();
        if !theta.is_all_finite() {
            return self.fail(Status::NumericalError);
        }
        // v0 = w0 + Vθ, d = d0 + Dθ, a column at a time (each entry adds its
        // terms in the order c = 0, 1, …).
        let (n, m) = (self.n, self.m);
        self.v0.copy_from_slice(&par.w0);
        self.d.copy_from_slice(&par.d0);
        for c in 0..np {
            let t = theta[c];
            axpy(&mut self.v0, t, &par.v[c * n..(c + 1) * n]);
            axpy(&mut self.d, t, &par.d[c * m..(c + 1) * m]);
        }
        self.finish(problem, start)
    }

    /// Forms the least-distance data from $(f, h)$: $v_0 = U^{-1}f$,
    /// $d_i = h_i/\nu_i + M_i v_0$.
    fn form(&mut self, p: &Problem, f: ColRef<'_, f64>, h: ColRef<'_, f64>) {
        let n = self.n;
        for c in 0..n {
            self.v0[c] = f[c];
        }
        upper_solve(&p.chol, n, &mut self.v0);
        p.rows.products(&self.v0, &mut self.y);
        // The block products now hold those of v0, not of u.
        self.stamp += 1;
        for i in 0..self.m {
            self.d[i] = if p.zero_row[i] {
                h[i]
            } else {
                h[i] * p.inv_norm[i] + p.rows.times(i, n, &self.v0, &self.y)
            };
        }
    }

    fn fail(&mut self, status: Status) -> &Solution {
        self.sol.status = status;
        self.sol.iterations = 0;
        self.sol.multipliers.clear();
        self.sol.working_set.clear();
        self.sol.working_set.extend_from_slice(&self.active);
        &self.sol
    }

    /// Runs the iteration on the formed data and fills the solution.
    fn finish(&mut self, p: &Problem, start: Instant) -> &Solution {
        let status = self.solve_ldp(p, start);
        let n = self.n;
        self.sol.status = status;
        self.sol.working_set.clear();
        self.sol.working_set.extend_from_slice(&self.active);
        self.sol.multipliers.clear();
        if status == Status::Solved {
            // x = U⁻ᵀ (u − v0).
            for c in 0..n {
                self.tmp[c] = self.u[c] - self.v0[c];
            }
            upper_transposed_solve(&p.chol, n, &mut self.tmp[..n]);
            for c in 0..n {
                self.sol.x[c] = self.tmp[c];
            }
            self.sol.objective = 0.5 * dot(&self.u, &self.u) - 0.5 * dot(&self.v0, &self.v0);
            for (q, &i) in self.active.iter().enumerate() {
                self.sol.multipliers.push(self.lam[q] * p.inv_norm[i]);
            }
        }
        &self.sol
    }

    /// Replaces the working set by its stage shift, without allocating.
    fn shift_working_set(&mut self, p: &Problem) {
        if p.shift.is_empty() {
            return;
        }
        self.shifted.clear();
        for &r in &self.active {
            let t = p.shift[r];
            if t != NO_ROW {
                self.shifted.push(t as usize);
            }
        }
        let rows = std::mem::take(&mut self.shifted);
        self.load_working_set(p, &rows);
        self.shifted = rows;
    }

    /// Solves the least-distance problem for the current `d`; on success `u`
    /// holds the minimizer.
    fn solve_ldp(&mut self, p: &Problem, start: Instant) -> Status {
        self.sol.iterations = 0;
        for &i in &p.zero_rows {
            if self.d[i] < -self.settings.primal_tol {
                // 0 ≤ h_i < 0: the row alone is the certificate.
                self.sol.farkas_rows.clear();
                self.sol.farkas_weights.clear();
                self.sol.farkas_rows.push(i);
                self.sol.farkas_weights.push(1.0);
                return Status::Infeasible;
            }
        }
        match self.settings.warm_start {
            WarmStart::Cold => self.clear_working_set(),
            WarmStart::Previous => {}
            WarmStart::Shifted => self.shift_working_set(p),
        }
        for l in self.lam.iter_mut() {
            *l = 0.0;
        }
        let cap = iter_cap(self.settings.max_iter);
        let mut pending: Option<(usize, f64)> = None;
        let mut iter = 0u32;
        loop {
            iter += 1;
            self.sol.iterations = iter;
            if iter > cap {
                return Status::MaxIterations;
            }
            if let Some(b) = self.settings.time_limit
                && iter.is_multiple_of(8)
                && start.elapsed() > b
            {
                return Status::TimeLimit;
            }
            if let Some((j, lam_j)) = pending.take() {
                if self.try_append(p, j) {
                    self.lam.push(lam_j);
                    continue;
                }
                match self.dependent_step(j, lam_j) {
                    Some(next) => {
                        pending = Some(next);
                        continue;
                    }
                    None => return self.certify_infeasible(p, j),
                }
            }
            let k = self.active.len();
            self.stationary_multipliers();
            // Blocking multiplier when stepping from λ to λ*.
            let mut tau = f64::INFINITY;
            let mut block = None;
            for q in 0..k {
                let ls = self.lam_star[q];
                if ls < -self.settings.dual_tol {
                    let l = self.lam[q];
                    let t = l / (l - ls);
                    if t < tau {
                        tau = t;
                        block = Some(q);
                    }
                }
            }
            if let Some(q) = block {
                for c in 0..k {
                    self.lam[c] += tau * (self.lam_star[c] - self.lam[c]);
                }
                self.remove(q);
                continue;
            }
            for q in 0..k {
                self.lam[q] = self.lam_star[q].max(0.0);
            }
            // Most violated row of Mu ≤ d. u is formed at every iteration: it
            // moves the slack bounds (see `most_violated`), and at the
            // optimum it is the solution.
            self.primal_from_multipliers();
            let add = self.most_violated(p);
            match add {
                None => return Status::Solved,
                Some(j) => pending = Some((j, 0.0)),
            }
        }
    }

    /// $u = -M_{\mathcal A}^\top \lambda$ from the cached working-set rows
    /// (each on its support).
    fn primal_from_multipliers(&mut self) {
        let n = self.n;
        self.u.iter_mut().for_each(|v| *v = 0.0);
        for (q, &s) in self.slot.iter().enumerate() {
            let l = self.lam[q];
            if l != 0.0 {
                let len = self.row_len[s];
                axpy(&mut self.u[..len], -l, &self.rows[s * n..s * n + len]);
            }
        }
    }

    /// Row `j` depends on the working set (p in `tmp2`): move along (1, −p).
    /// Returns the row to add next with its multiplier, or `None` when the
    /// direction is a certificate of infeasibility.
    fn dependent_step(&mut self, j: usize, lam_j: f64) -> Option<(usize, f64)> {
        let k = self.active.len();
        let mut tau = f64::INFINITY;
        let mut block = None;
        for q in 0..k {
            let pp = self.tmp2[q];
            if pp > self.settings.dual_tol {
                let t = self.lam[q] / pp;
                if t < tau {
                    tau = t;
                    block = Some(q);
                }
            }
        }
        let q = block?;
        for c in 0..k {
            self.lam[c] -= tau * self.tmp2[c];
            if self.lam[c] < 0.0 {
                self.lam[c] = 0.0;
            }
        }
        self.remove(q);
        Some((j, lam_j + tau))
    }

    /// Checks the Farkas certificate y = (e_j, −p) (p ≤ 0 in `tmp2`) and
    /// returns `Infeasible` (with the certificate in the solution) when it
    /// holds numerically, else `NumericalError`.
    fn certify_infeasible(&mut self, p: &Problem, j: usize) -> Status {
        let n = self.n;
        let k = self.active.len();
        self.sol.farkas_rows.clear();
        self.sol.farkas_weights.clear();
        self.sol.farkas_rows.push(j);
        self.sol.farkas_weights.push(p.inv_norm[j]);
        // r = Mᵀ y, dᵀy.
        let mut dy = self.d[j];
        self.u.iter_mut().for_each(|v| *v = 0.0);
        let lj = p.rows.row_into(j, n, &mut self.cand_row);
        self.u[..lj].copy_from_slice(&self.cand_row[..lj]);
        let mut ysum = 1.0;
        for q in 0..k {
            let y = (-self.tmp2[q]).max(0.0);
            ysum += y;
            let i = self.active[q];
            if y > 0.0 {
                self.sol.farkas_rows.push(i);
                self.sol.farkas_weights.push(y * p.inv_norm[i]);
            }
            dy += y * self.d[i];
            let s = self.slot[q];
            let len = self.row_len[s];
            axpy(&mut self.u[..len], y, &self.rows[s * n..s * n + len]);
        }
        let res = dot(&self.u, &self.u).sqrt();
        // Any feasible u would satisfy rᵀu ≤ dᵀy < 0, hence ‖u‖ ≥ |dᵀy| / ‖r‖.
        // Accept the certificate only if that bound is far beyond any sane
        // solution (10⁶ times the size of the data).
        let dscale = 1.0 + self.d.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        if dy < -self.settings.primal_tol * ysum && res * 1e6 * dscale < -dy {
            Status::Infeasible
        } else {
            Status::NumericalError
        }
    }
}
