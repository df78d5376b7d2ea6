//! The mutable solver state: [`Workspace`] and the dual active-set iteration.

use crate::linalg::{axpy, back_unit_transposed, backward_transposed, dot, forward};
use crate::problem::{GramPolicy, NO_ROW, Problem};
use crate::settings::{Settings, WarmStart};
use crate::solution::{Solution, Status};
use faer::ColRef;
use std::time::Instant;

/// "No cached Gram column".
const NO_SLOT: u32 = u32::MAX;

/// The cost of one gathered Gram entry in streamed doubles: the rows left by
/// the bounds are spread over the problem, so each entry $(M M_q^\top)_r$
/// read from a Gram column is a cache line of its own (8 doubles), while a
/// streamed column or a row of $M$ is read line after line.
const GATHER_COST: usize = 8;

/// How `most_violated` evaluates the slacks it cannot skip, chosen per call
/// by the number of doubles it reads (`SlackPath::choose`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum SlackPath {
    /// $s_r = d_r + \sum_q \lambda_q (M M_q^\top)_r$, streaming every
    /// working-set Gram column over all rows ($|\mathcal A|\,r$ doubles).
    Stream,
    /// The same sum, gathering the entries of the needed rows only
    /// ($|\mathcal A|$ cache lines per row).
    Gather,
    /// $s_r = d_r - M_r u$ from the row itself ($n$ doubles per row).
    Direct,
}

impl SlackPath {
    /// The path that reads the fewest doubles for `need` of `m` rows with a
    /// working set of `k` rows in `n` variables; [`SlackPath::Direct`] when
    /// some working-set row has no Gram column (`gram` false). Stream and
    /// Gather give the same bits (the same sum in the same order); Direct
    /// rounds differently, within the allowance of the slack bounds.
    fn choose(gram: bool, need: usize, m: usize, k: usize, n: usize) -> Self {
        if !gram {
            return SlackPath::Direct;
        }
        let stream = k.saturating_mul(m);
        let gather = need.saturating_mul(k).saturating_mul(GATHER_COST);
        let direct = need.saturating_mul(n);
        if stream <= gather && stream <= direct {
            SlackPath::Stream
        } else if gather <= direct {
            SlackPath::Gather
        } else {
            SlackPath::Direct
        }
    }
}

/// The mutable state of the solver for one [`Problem`]: working set, its
/// $\bar L D \bar L^\top$ factors, multipliers, buffers, the lazy Gram cache
/// ([`GramPolicy::Lazy`]) and the [`Solution`]. Everything is allocated by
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
    /// Lazily cached Gram columns M M_iᵀ (r each); `gram_slot[i]` is the
    /// column index or `NO_SLOT`.
    gram: Vec<f64>,
    gram_slot: Vec<u32>,
    gram_used: usize,
    gram_capacity: usize,
    mu: Vec<f64>,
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
    /// A slack path imposed on `most_violated` (the tests' cross-check of
    /// the three paths).
    #[cfg(test)]
    force_path: Option<SlackPath>,
}

/// A cap on the iterations counter (`u32`).
fn iter_cap(max_iter: usize) -> u32 {
    u32::try_from(max_iter).unwrap_or(u32::MAX - 1)
}

impl Workspace {
    /// A workspace for `problem`, with every buffer allocated.
    ///
    /// With [`GramPolicy::Lazy`] this holds the Gram cache, $r\min(r, 4n)$
    /// doubles.
    pub fn new(problem: &Problem, settings: Settings) -> Self {
        let (n, m) = (problem.n, problem.m);
        let gram_capacity = match problem.policy {
            GramPolicy::Lazy => m.min(4 * n),
            GramPolicy::Precomputed => 0,
        };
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
            lam: Vec::with_capacity(n),
            lam_star: vec![0.0; n],
            ldl_l: vec![0.0; n * n],
            ldl_d: vec![0.0; n],
            tmp: vec![0.0; n.max(1)],
            tmp2: vec![0.0; n.max(1)],
            shifted: Vec::with_capacity(n),
            cand: Vec::with_capacity(n),
            gram: vec![0.0; m * gram_capacity],
            gram_slot: vec![NO_SLOT; if gram_capacity > 0 { m } else { 0 }],
            gram_used: 0,
            gram_capacity,
            mu: vec![0.0; m],
            slack_lb: vec![f64::NEG_INFINITY; m],
            drift: 0.0,
            u_seen: vec![0.0; n],
            l1_seen: 0.0,
            d_rec: vec![0.0; m],
            need: Vec::with_capacity(m),
            sol: Solution::new(n),
            #[cfg(test)]
            force_path: None,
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
            + self.lam.capacity()
            + self.lam_star.len()
            + self.ldl_l.len()
            + self.ldl_d.len()
            + self.tmp.len()
            + self.tmp2.len()
            + self.gram.len()
            + self.mu.len()
            + self.slack_lb.len()
            + self.u_seen.len()
            + self.d_rec.len()
            + self.sol.x.nrows()
            + self.sol.multipliers.capacity()
            + self.sol.farkas_weights.capacity();
        let idx = self.active.capacity()
            + self.shifted.capacity()
            + self.cand.capacity()
            + self.need.capacity()
            + self.sol.working_set.capacity()
            + self.sol.farkas_rows.capacity();
        floats * f + idx * u + self.in_active.len() + self.gram_slot.len() * 4
    }

    /// Forgets the working set, so that the next solve starts cold.
    pub fn clear_working_set(&mut self) {
        for &i in &self.active {
            self.in_active[i] = false;
        }
        self.active.clear();
        self.lam.clear();
    }

    /// Replaces the working set by `rows`; dependent, vanishing, repeated or
    /// out-of-range rows are skipped. The next solve starts from it (with
    /// [`WarmStart::Previous`]; [`WarmStart::Shifted`] shifts it first,
    /// [`WarmStart::Cold`] ignores it). Typical use: the final working set of
    /// a problem with the same rows and nearby data, so that the next solve
    /// takes a few iterations instead of a cold start's many. Costs one
    /// factorization, $O(|\mathcal A|^3)$ (bit for bit the factors that
    /// appending the rows one by one gives), and allocates nothing.
    ///
    /// # Panics
    /// If this workspace was made for another problem.
    #[track_caller]
    pub fn set_working_set(&mut self, problem: &Problem, rows: &[usize]) {
        self.check(problem);
        self.load_working_set(problem, rows);
    }

    /// Makes `rows` the working set (λ = 0), as if they were appended one
    /// by one with `try_append`, skipping the dependent ones.
    ///
    /// When no row is dependent (the usual case: a working set carried over
    /// from a nearby problem) the factorization is computed in one
    /// right-looking pass (`factor_candidates`): the same operations on the
    /// same operands, in the same order for every entry, as the appends, so
    /// the factors agree bit for bit, but as contiguous updates instead of
    /// one triangular solve per row ($|\mathcal A|^3/6$ vectorized
    /// multiply-adds instead of as many dependent ones). Otherwise the rows
    /// are appended one by one.
    fn load_working_set(&mut self, p: &Problem, rows: &[usize]) {
        self.clear_working_set();
        // Candidates: in range, not vanishing, first occurrence, at most n
        // (more are dependent); `in_active` marks them meanwhile.
        self.cand.clear();
        for &r in rows {
            if self.cand.len() < self.n && r < self.m && !p.zero_row[r] && !self.in_active[r] {
                self.in_active[r] = true;
                self.cand.push(r);
            }
        }
        if self.factor_candidates(p) {
            self.active.extend_from_slice(&self.cand);
            self.lam.resize(self.active.len(), 0.0);
            return;
        }
        for &r in &self.cand {
            self.in_active[r] = false;
        }
        for &r in rows {
            if r < self.m && !p.zero_row[r] && !self.in_active[r] && self.try_append(p, r) {
                self.lam.push(0.0);
            }
        }
    }

    /// The $\bar L D \bar L^\top$ factors of the Gram matrix of `cand` (in
    /// that order) into `ldl_l`, `ldl_d`; false as soon as a pivot is at or
    /// below the dependence tolerance (a dependent row: the caller appends
    /// one by one instead).
    ///
    /// Entry $(r, s)$, $s < r$, starts at $(M M^\top)_{rs}$ and receives, for
    /// $c = 0, 1, …, s - 1$, $-\bar L_{sc} W_{rc}$ with $W_{rc}$ its column-$c$
    /// value once final; the pivot of $r$ starts at 1 and receives
    /// $-W_{rc}^2 / D_c$: the forward substitution and the pivot of an
    /// append, reordered across rows only.
    fn factor_candidates(&mut self, p: &Problem) -> bool {
        let (n, k) = (self.n, self.cand.len());
        for a in 0..k {
            let r = self.cand[a];
            self.cache_gram(p, r);
        }
        for a in 0..k {
            let j = self.cand[a];
            for b in 0..a {
                self.ldl_l[a * n + b] = self.gram_between(p, self.cand[b], j);
            }
            self.ldl_d[a] = 1.0;
        }
        for c in 0..k {
            let dc = self.ldl_d[c];
            if dc.is_nan() || dc <= self.settings.dependence_tol {
                return false;
            }
            for r in c + 1..k {
                self.tmp[r] = self.ldl_l[r * n + c] / dc;
            }
            for r in c + 1..k {
                let w = self.ldl_l[r * n + c];
                let lc = &self.tmp[c + 1..r];
                for (a, &l) in self.ldl_l[r * n + c + 1..r * n + r].iter_mut().zip(lc) {
                    *a -= l * w;
                }
                self.ldl_d[r] -= w * w / dc;
                self.ldl_l[r * n + c] = self.tmp[r];
            }
        }
        true
    }

    /// $M_i M_j^\top$ from the Gram matrix where it holds the entry, else as
    /// a dot product (the same bits either way; see `gram_products`).
    fn gram_between(&self, p: &Problem, i: usize, j: usize) -> f64 {
        let (n, m) = (self.n, self.m);
        match p.policy {
            GramPolicy::Precomputed => p.gram[j * m + i],
            GramPolicy::Lazy => {
                if self.gram_slot[j] != NO_SLOT {
                    self.gram[self.gram_slot[j] as usize * m + i]
                } else if self.gram_slot[i] != NO_SLOT {
                    self.gram[self.gram_slot[i] as usize * m + j]
                } else {
                    dot(&p.rows[i * n..(i + 1) * n], &p.rows[j * n..(j + 1) * n])
                }
            }
        }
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

    /// Forms the least-distance data from $(f, h)$: $v_0 = L^{-1}f$,
    /// $d_i = h_i/\nu_i + M_i v_0$.
    fn form(&mut self, p: &Problem, f: ColRef<'_, f64>, h: ColRef<'_, f64>) {
        let n = self.n;
        for c in 0..n {
            self.v0[c] = f[c];
        }
        forward(&p.chol, n, &mut self.v0);
        for i in 0..self.m {
            self.d[i] = if p.zero_row[i] {
                h[i]
            } else {
                h[i] * p.inv_norm[i] + dot(&p.rows[i * n..(i + 1) * n], &self.v0)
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
            // x = L⁻ᵀ (u − v0).
            for c in 0..n {
                self.tmp[c] = self.u[c] - self.v0[c];
            }
            backward_transposed(&p.chol, n, &mut self.tmp[..n]);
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

    /// Appends row `j` to the factorization if it is independent of the
    /// working set; returns false (with p, $M_j^\top = M_{\mathcal A}^\top p$,
    /// in `tmp2`) when it is dependent.
    fn try_append(&mut self, p: &Problem, j: usize) -> bool {
        let n = self.n;
        let k = self.active.len();
        if k >= n {
            // n independent rows already span the space: j is dependent.
            self.dependent_direction(p, j);
            return false;
        }
        // y = M_A M_jᵀ, then w = L̄⁻¹ y.
        self.gram_products(p, j);
        for q in 0..k {
            let mut s = self.tmp[q];
            let lrow = &self.ldl_l[q * n..q * n + q];
            for c in 0..q {
                s -= lrow[c] * self.tmp[c];
            }
            self.tmp[q] = s;
        }
        // δ = ‖M_j‖² − Σ w_q² / D_q, with ‖M_j‖ = 1.
        let mut delta = 1.0;
        for q in 0..k {
            delta -= self.tmp[q] * self.tmp[q] / self.ldl_d[q];
        }
        if delta <= self.settings.dependence_tol {
            // p solves L̄ᵀ p = D⁻¹ w.
            for q in 0..k {
                self.tmp2[q] = self.tmp[q] / self.ldl_d[q];
            }
            back_unit_transposed(&self.ldl_l, n, k, &mut self.tmp2[..k]);
            return false;
        }
        for q in 0..k {
            self.ldl_l[k * n + q] = self.tmp[q] / self.ldl_d[q];
        }
        self.ldl_d[k] = delta;
        self.active.push(j);
        self.in_active[j] = true;
        self.cache_gram(p, j);
        true
    }

    /// $y = M_{\mathcal A} M_j^\top$ into `tmp[..|A|]`: from the Gram matrix
    /// where it holds the entry (the precomputed one, or a cached column of
    /// $j$ or of the working-set row), else as a dot product of the two rows.
    /// Every Gram entry is that same dot product (the products commute and
    /// are summed in the same order), so the two sources agree bit for bit
    /// and only the work differs: $O(|\mathcal A|)$ instead of
    /// $O(|\mathcal A|\,n)$.
    fn gram_products(&mut self, p: &Problem, j: usize) {
        for q in 0..self.active.len() {
            self.tmp[q] = self.gram_between(p, self.active[q], j);
        }
    }

    /// For `k = n`: p with $M_j^\top = M_{\mathcal A}^\top p$ ($M_{\mathcal A}$
    /// square and invertible), in `tmp2`.
    fn dependent_direction(&mut self, p: &Problem, j: usize) {
        let n = self.n;
        let k = self.active.len();
        self.gram_products(p, j);
        // (M_A M_Aᵀ) p = M_A M_jᵀ.
        for q in 0..k {
            let mut s = self.tmp[q];
            for c in 0..q {
                s -= self.ldl_l[q * n + c] * self.tmp[c];
            }
            self.tmp[q] = s;
        }
        for q in 0..k {
            self.tmp2[q] = self.tmp[q] / self.ldl_d[q];
        }
        back_unit_transposed(&self.ldl_l, n, k, &mut self.tmp2[..k]);
    }

    /// Removes the working-set entry at position `pos` (a rank-one update of
    /// the trailing block of $\bar L D \bar L^\top$).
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
        for (q, &i) in self.active.iter().enumerate() {
            self.lam_star[q] = -self.d[i];
        }
        for q in 0..k {
            let mut s = self.lam_star[q];
            for c in 0..q {
                s -= self.ldl_l[q * n + c] * self.lam_star[c];
            }
            self.lam_star[q] = s;
        }
        for q in 0..k {
            self.lam_star[q] /= self.ldl_d[q];
        }
        back_unit_transposed(&self.ldl_l, n, k, &mut self.lam_star[..k]);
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
            // Most violated row: s = d − M u, with M u = −Σ_q λ_q (M M_qᵀ)
            // from the Gram columns or directly from the rows, whichever reads
            // less (`SlackPath`). u is formed at every iteration: it moves the
            // slack bounds (see `most_violated`), and at the optimum it is the
            // solution.
            self.primal_from_multipliers(p);
            let add = self.most_violated(p);
            match add {
                None => return Status::Solved,
                Some(j) => pending = Some((j, 0.0)),
            }
        }
    }

    /// $u = -M_{\mathcal A}^\top \lambda$.
    fn primal_from_multipliers(&mut self, p: &Problem) {
        let n = self.n;
        self.u.iter_mut().for_each(|v| *v = 0.0);
        for (q, &i) in self.active.iter().enumerate() {
            let l = self.lam[q];
            if l != 0.0 {
                for (uc, &rc) in self.u.iter_mut().zip(&p.rows[i * n..(i + 1) * n]) {
                    *uc -= l * rc;
                }
            }
        }
    }

    /// Caches the Gram column of row `i` if the policy is lazy and there is room.
    fn cache_gram(&mut self, p: &Problem, i: usize) {
        if self.gram_capacity == 0
            || self.gram_slot[i] != NO_SLOT
            || self.gram_used >= self.gram_capacity
        {
            return;
        }
        let n = self.n;
        let slot = self.gram_used;
        self.gram_used += 1;
        self.gram_slot[i] = slot as u32;
        let (m, mi) = (self.m, &p.rows[i * n..(i + 1) * n]);
        let col = &mut self.gram[slot * m..(slot + 1) * m];
        for r in 0..m {
            col[r] = dot(&p.rows[r * n..(r + 1) * n], mi);
        }
    }

    /// Whether every working-set row has a Gram column.
    fn gram_ready(&self, p: &Problem) -> bool {
        match p.policy {
            GramPolicy::Precomputed => true,
            GramPolicy::Lazy => self.active.iter().all(|&i| self.gram_slot[i] != NO_SLOT),
        }
    }

    /// The rounding allowance $\tau = 8(2n + 2)(1 + \sqrt n)\,\epsilon$ of the
    /// slack bounds (see `most_violated`; a working set has at
    /// most $n$ rows); `None` (no bounds) for dimensions where it would not
    /// be small.
    fn tau(&self) -> Option<f64> {
        let n = self.n as f64;
        let tau = 8.0 * (2.0 * n + 2.0) * (1.0 + n.sqrt()) * f64::EPSILON;
        (tau < 1e-3).then_some(tau)
    }

    /// The most violated row of $Mu \le d$ at the current $u$ (by more than
    /// the primal tolerance), or `None` at an optimum: the first row, in
    /// index order, of least computed slack
    /// $s_r = d_r + \sum_q \lambda_q (M M_q^\top)_r$ (from the Gram columns
    /// when every working-set row has one, else $s_r = d_r - M_r u$).
    ///
    /// # Bounds
    /// Only rows whose slack could be negative are evaluated; the others are
    /// proven satisfied, so the row chosen and the verdict are those of a
    /// full scan, bit for bit. Two proofs, with unit rows $\|M_r\| = 1$:
    /// - $s_r \ge d_r - \|u\|$;
    /// - a lower bound recorded when $s_r$ was last evaluated, carried over
    ///   with $|s_r(u') - s_r(u)| \le \|u' - u\|$ (a cumulative `drift` of
    ///   $u$ since then) and the change of $d_r$ since then (new solves).
    ///
    /// Every bound is lowered by the rounding of what it is compared with:
    /// a computed slack differs from the exact one by at most
    /// $\tau(|d_r| + 2\|\lambda\|_1)$ (`tau`), a computed $u$
    /// from $-M_{\mathcal A}^\top\lambda$ by $\tau\|\lambda\|_1$, and each
    /// update of a bound by a few units of its own rounding. In the steady
    /// state of a receding-horizon loop $u$ moves little from step to step,
    /// so most rows are skipped: an iteration then costs $O(r)$ plus
    /// $O(|\mathcal A|)$ per row near activity, instead of $O(r|\mathcal A|)$.
    fn most_violated(&mut self, p: &Problem) -> Option<usize> {
        let (n, m) = (self.n, self.m);
        let l1: f64 = self.lam.iter().map(|l| l.abs()).sum();
        let tau = self.tau();
        // The drift of u since the last call (an upper bound on the exact
        // distance), and the ‖u‖ screen.
        let mut du2 = 0.0;
        for c in 0..n {
            let t = self.u[c] - self.u_seen[c];
            du2 += t * t;
        }
        self.u_seen.copy_from_slice(&self.u);
        let (ubound, t) = match tau {
            Some(t) => {
                let du = du2.sqrt();
                let e = 2.0 * f64::EPSILON;
                let step = du * (1.0 + t) + t * (l1 + self.l1_seen);
                self.drift = self.drift + step + e * (self.drift + step);
                let unorm = dot(&self.u, &self.u).sqrt();
                let b = (unorm * (1.0 + t) + t * l1) / (1.0 - t) * (1.0 + t);
                (if b.is_finite() { b } else { f64::INFINITY }, t)
            }
            None => (f64::INFINITY, f64::INFINITY),
        };
        self.l1_seen = l1;
        let drift = self.drift;
        let e = 4.0 * f64::EPSILON;
        // A row is skipped when a bound proves its computed slack positive.
        self.need.clear();
        for r in 0..m {
            let d = self.d[r];
            if d > ubound || self.in_active[r] || p.zero_row[r] {
                continue;
            }
            // The recorded bound, moved by the change of d_r since.
            let (b, dr) = (self.slack_lb[r], self.d_rec[r]);
            let lb = b + (d - dr) - drift;
            let margin = t * (d.abs() + 2.0 * l1) + e * (b.abs() + d.abs() + dr.abs() + drift);
            if lb > margin {
                continue;
            }
            self.need.push(r);
        }
        let k = self.active.len();
        let path = SlackPath::choose(self.gram_ready(p), self.need.len(), m, k, n);
        #[cfg(test)]
        let path = self.force_path.filter(|_| self.gram_ready(p)).unwrap_or(path);
        if path != SlackPath::Direct {
            let stream = path == SlackPath::Stream;
            // s_r = d_r + Σ_q λ_q (M M_qᵀ)_r, column by column in working-set
            // order (so that every row sums its terms in the same order):
            // streamed over all rows when most are needed, else over the
            // needed rows only (the lines of column q they fall in).
            self.mu.copy_from_slice(&self.d);
            for (q, &i) in self.active.iter().enumerate() {
                let l = self.lam[q];
                if l != 0.0 {
                    let col = match p.policy {
                        GramPolicy::Precomputed => &p.gram[i * m..(i + 1) * m],
                        GramPolicy::Lazy => {
                            let slot = self.gram_slot[i] as usize;
                            &self.gram[slot * m..(slot + 1) * m]
                        }
                    };
                    if stream {
                        axpy(&mut self.mu, l, col);
                    } else {
                        for &r in &self.need {
                            self.mu[r] += l * col[r];
                        }
                    }
                }
            }
        }
        let mut worst = -self.settings.primal_tol;
        let mut add = None;
        for idx in 0..self.need.len() {
            let r = self.need[idx];
            let s = if path == SlackPath::Direct {
                self.d[r] - dot(&p.rows[r * n..(r + 1) * n], &self.u)
            } else {
                self.mu[r]
            };
            // The bound recorded for later calls (NaN-safe: a NaN bound
            // proves nothing and the row is evaluated again).
            let b = s - t * (self.d[r].abs() + 2.0 * l1);
            self.slack_lb[r] = b + drift - e * (b.abs() + drift);
            self.d_rec[r] = self.d[r];
            if s < worst {
                worst = s;
                add = Some(r);
            }
        }
        debug_assert_eq!(add, self.full_scan(p, path), "the slack bounds skipped the row to add");
        add
    }

    /// The most violated row by evaluating every slack, as `most_violated`
    /// would without bounds (the check of its bounds in debug builds).
    fn full_scan(&self, p: &Problem, path: SlackPath) -> Option<usize> {
        let (n, m) = (self.n, self.m);
        let gram = path != SlackPath::Direct;
        let mut worst = -self.settings.primal_tol;
        let mut add = None;
        for r in 0..m {
            if self.in_active[r] || p.zero_row[r] {
                continue;
            }
            let s = if gram {
                let mut s = self.d[r];
                for (q, &i) in self.active.iter().enumerate() {
                    let l = self.lam[q];
                    if l != 0.0 {
                        s += l * match p.policy {
                            GramPolicy::Precomputed => p.gram[i * m + r],
                            GramPolicy::Lazy => self.gram[self.gram_slot[i] as usize * m + r],
                        };
                    }
                }
                s
            } else {
                self.d[r] - dot(&p.rows[r * n..(r + 1) * n], &self.u)
            };
            if s < worst {
                worst = s;
                add = Some(r);
            }
        }
        add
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
        self.u.copy_from_slice(&p.rows[j * n..(j + 1) * n]);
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
            let r = &p.rows[i * n..(i + 1) * n];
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
            Status::Infeasible
        } else {
            Status::NumericalError
        }
    }
}

#[cfg(test)]
mod tests {
    //! The one-pass factorization of a loaded working set against appends.
    use super::*;
    use faer::Mat;

    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            let s = &mut self.0;
            *s ^= *s << 13;
            *s ^= *s >> 7;
            *s ^= *s << 17;
            (*s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
    }

    /// A random problem with `n` variables and `m` rows, row 1 a multiple of
    /// row 0 (so that loading both makes one dependent).
    fn problem(n: usize, m: usize, policy: GramPolicy, seed: u64) -> Problem {
        let mut g = Rng(seed | 1);
        let a = Mat::from_fn(n, n, |_, _| g.next());
        let h = a.transpose() * &a + Mat::<f64>::identity(n, n) * 0.1;
        let h = Mat::from_fn(n, n, |i, j| 0.5 * (h[(i, j)] + h[(j, i)]));
        let mut gm = Mat::from_fn(m, n, |_, _| g.next());
        for j in 0..n {
            gm[(1, j)] = 3.0 * gm[(0, j)];
        }
        Problem::new(h.as_ref(), gm.as_ref(), policy).unwrap()
    }

    /// The working set, factors and Gram cache after appending `rows` one by one.
    fn appended(p: &Problem, rows: &[usize]) -> Workspace {
        let mut ws = Workspace::new(p, Settings::default());
        for &r in rows {
            if r < ws.m && !p.zero_row[r] && !ws.in_active[r] && ws.try_append(p, r) {
                ws.lam.push(0.0);
            }
        }
        ws
    }

    fn factors(ws: &Workspace) -> (Vec<usize>, Vec<u64>, Vec<u64>) {
        let (n, k) = (ws.n, ws.active.len());
        let l = (0..k).flat_map(|r| (0..r).map(move |c| (r, c))).map(|(r, c)| ws.ldl_l[r * n + c]);
        (
            ws.active.clone(),
            l.map(f64::to_bits).collect(),
            ws.ldl_d[..k].iter().map(|v| v.to_bits()).collect(),
        )
    }

    #[test]
    fn the_slack_path_reads_the_fewest_doubles() {
        use SlackPath::*;
        // Without every Gram column only the rows themselves can be used.
        assert_eq!(SlackPath::choose(false, 10, 1000, 2, 100), Direct);
        // Most rows needed, a small working set: stream the columns.
        assert_eq!(SlackPath::choose(true, 900, 1000, 5, 100), Stream);
        // Few rows, a tiny working set: gather their entries.
        assert_eq!(SlackPath::choose(true, 20, 1000, 2, 100), Gather);
        // Few rows, a large working set (the case study at N = 100: an entry
        // per working-set row and cache line): the rows themselves.
        assert_eq!(SlackPath::choose(true, 60, 1428, 68, 202), Direct);
        // Many rows and a large working set: streaming still reads less.
        assert_eq!(SlackPath::choose(true, 1000, 1428, 56, 202), Stream);
        assert_eq!(SlackPath::choose(true, usize::MAX, usize::MAX, 3, 4), Stream);
    }

    /// A warm-started sequence of solves with every slack evaluation forced
    /// onto `path`: (status, working set, x, objective) per solve.
    fn forced(
        p: &Problem,
        path: Option<SlackPath>,
        seed: u64,
    ) -> Vec<(Status, Vec<usize>, Vec<f64>, f64)> {
        let (n, m) = (p.n, p.m);
        let mut g = Rng(seed | 1);
        let f0 = faer::Col::<f64>::from_fn(n, |_| 3.0 * g.next());
        let h0 = faer::Col::<f64>::from_fn(m, |_| 0.2 + g.next().abs());
        let mut ws = Workspace::new(p, Settings::default());
        ws.force_path = path;
        let mut out = Vec::new();
        for k in 0..25 {
            // Data that drifts, as in a receding-horizon loop.
            let t = 0.15 * k as f64;
            let f = faer::Col::<f64>::from_fn(n, |i| f0[i] * (1.0 + t.sin()) + 0.1 * g.next());
            let h = faer::Col::<f64>::from_fn(m, |i| h0[i] + 0.05 * g.next());
            let sol = ws.solve(p, f.as_ref(), h.as_ref());
            let x = sol.x().map_or(Vec::new(), |x| x.iter().copied().collect());
            out.push((sol.status(), sol.working_set().to_vec(), x, sol.objective().unwrap_or(0.0)));
        }
        out
    }

    #[test]
    fn every_slack_path_reaches_the_same_solutions() {
        for seed in 1..5 {
            let p = problem(16, 120, GramPolicy::Precomputed, seed);
            let stream = forced(&p, Some(SlackPath::Stream), seed);
            let gather = forced(&p, Some(SlackPath::Gather), seed);
            let direct = forced(&p, Some(SlackPath::Direct), seed);
            let chosen = forced(&p, None, seed);
            assert!(stream.iter().any(|s| s.0 == Status::Solved && s.1.len() > 2), "seed {seed}");
            // The two Gram paths compute the same sums in the same order.
            let bits = |v: &[(Status, Vec<usize>, Vec<f64>, f64)]| {
                v.iter()
                    .map(|(s, w, x, o)| {
                        (
                            *s,
                            w.clone(),
                            x.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                            o.to_bits(),
                        )
                    })
                    .collect::<Vec<_>>()
            };
            assert_eq!(bits(&stream), bits(&gather), "seed {seed}");
            // The rows themselves round differently: the same verdicts and
            // optimal points within the solver's tolerances.
            for other in [&direct, &chosen] {
                for (k, (a, b)) in stream.iter().zip(other.iter()).enumerate() {
                    assert_eq!(a.0, b.0, "seed {seed}, solve {k}");
                    let dx = a.2.iter().zip(&b.2).map(|(u, v)| (u - v).abs()).fold(0.0, f64::max);
                    assert!(dx <= 1e-8, "seed {seed}, solve {k}: |Δx| = {dx}");
                    assert!(
                        (a.3 - b.3).abs() <= 1e-9 * (1.0 + a.3.abs()),
                        "seed {seed}, solve {k}"
                    );
                }
            }
        }
    }

    #[test]
    fn loading_a_working_set_factors_it_as_appends_do() {
        for policy in [GramPolicy::Lazy, GramPolicy::Precomputed] {
            for seed in 1..6 {
                let (n, m) = (14, 60);
                let p = problem(n, m, policy, seed);
                // Independent rows (the one-pass factorization), then with the
                // dependent row 1 after row 0 (appends), then more rows than
                // variables (the surplus is dependent).
                let sets: [Vec<usize>; 3] = [
                    vec![7, 3, 22, 40, 0, 59, 12, 31],
                    vec![7, 0, 1, 22, 40, 3, 7, 59],
                    (2..2 + n + 4).rev().collect(),
                ];
                for rows in &sets {
                    let mut ws = Workspace::new(&p, Settings::default());
                    ws.set_working_set(&p, rows);
                    let want = appended(&p, rows);
                    assert_eq!(factors(&ws), factors(&want), "{policy:?}, seed {seed}, {rows:?}");
                    assert_eq!(ws.lam.len(), ws.active.len());
                    assert!(ws.active.iter().all(|&r| ws.in_active[r]));
                    assert_eq!(ws.in_active.iter().filter(|&&b| b).count(), ws.active.len());
                }
            }
        }
    }
}
