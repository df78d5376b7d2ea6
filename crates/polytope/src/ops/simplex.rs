//! The crate's vertex simplex: a small dense simplex with checked answers.
//!
//! This module owns one job: $\max_x c^\top x$ subject to $A x \le b$ for a
//! handful of free variables ($n \lesssim 12$) and up to a few thousand
//! rows, started from a known feasible point or warm-started from the
//! optimal basis of the previous objective. [`maximize`] is the raw vertex
//! simplex (Redundancy removal calls it directly with its own interior
//! point); [`crate::ops::lp_core::Core`] wraps it into a general LP solver
//! with exact power-of-two scaling, a phase 1 with a Farkas certificate for
//! infeasibility, warm starts across objectives and re-checked certificates
//! for every answer. [`crate::lp::LpSolver`] runs every LP of the crate
//! through that core and uses clarabel only when no certificate could be
//! produced.
//!
//! The method works on vertex bases ($n$ active rows): the multipliers of
//! the basis rows decide the leaving row (Dantzig's rule, or Bland's after
//! a degenerate step, which rules out cycling), and Harris' two-pass ratio
//! test with a tiny bound shift picks the entering row with the
//! best-conditioned pivot among the near-minimal ratios. Clarkson's algorithm and the clean-up
//! after Fourier–Motzkin solve thousands of such LPs on one constraint set;
//! clarabel's interior-point iterations cost 0.2–4 ms each for those sizes,
//! a warm-started vertex simplex a few microseconds.
//!
//! # Design
//! Nothing here is trusted blindly. The caller checks every answer by a
//! certificate: an optimal vertex is primal feasible (checked row by row) and
//! its multipliers $y = A_B^{-\top} c \ge 0$ are dual feasible, so its value
//! is the LP optimum up to rounding; an unbounded answer comes with a
//! feasible point and a recession direction. When a certificate fails (a
//! near-singular basis, cycling, a set with lines) the outcome is
//! [`Outcome::Failed`] and callers fall back to clarabel through
//! [`crate::lp::LpSolver`].

use crate::kernel::dot;

/// Result of one simplex run.
#[derive(Debug, Clone)]
pub(crate) enum Outcome {
    /// An optimal vertex `x` (checked primal feasible) with basis rows
    /// `basis` whose multipliers `y` (`c = Σ_k y_k a_{basis[k]}`) were
    /// checked non-negative.
    Optimal { x: Vec<f64>, basis: Vec<usize>, value: f64, y: Vec<f64> },
    /// A feasible point `x` and a direction `d` with `A d ≤ 0` (checked) and
    /// `cᵀd > 0`.
    Unbounded { x: Vec<f64>, d: Vec<f64> },
    /// A checked feasible vertex whose value exceeds the caller's
    /// `stop_above` (the run stopped early).
    Reached { x: Vec<f64>, basis: Vec<usize> },
    /// No reliable answer.
    Failed,
}

/// Inequalities `A x ≤ b`, stored row-major and column-major (the latter
/// makes `A d` a few vectorizable passes over contiguous memory).
#[derive(Debug, Clone, Default)]
pub(crate) struct Rows {
    pub n: usize,
    pub a: Vec<f64>,
    pub b: Vec<f64>,
    cols: Vec<Vec<f64>>,
}

impl Rows {
    pub fn new(n: usize) -> Self {
        Rows { n, a: Vec::new(), b: Vec::new(), cols: vec![Vec::new(); n] }
    }
    /// `out = A d`.
    pub fn mul(&self, d: &[f64], out: &mut [f64]) {
        let m = self.len();
        let out = &mut out[..m];
        out.fill(0.0);
        for (col, &dr) in self.cols.iter().zip(d) {
            if dr != 0.0 {
                for (o, &v) in out.iter_mut().zip(col) {
                    *o += dr * v;
                }
            }
        }
    }
    pub fn len(&self) -> usize {
        self.b.len()
    }
    pub fn push(&mut self, row: &[f64], rhs: f64) {
        debug_assert_eq!(row.len(), self.n);
        self.a.extend_from_slice(row);
        for (c, &v) in self.cols.iter_mut().zip(row) {
            c.push(v);
        }
        self.b.push(rhs);
    }
    #[inline]
    pub fn row(&self, i: usize) -> &[f64] {
        &self.a[i * self.n..(i + 1) * self.n]
    }
    #[inline]
    pub fn dot_row(&self, i: usize, x: &[f64]) -> f64 {
        dot(self.row(i), x)
    }
    /// Largest violation `max_i (a_i x − b_i)` (−∞ without rows).
    #[cfg(test)]
    pub fn max_violation(&self, x: &[f64]) -> f64 {
        (0..self.len()).map(|i| self.dot_row(i, x) - self.b[i]).fold(f64::NEG_INFINITY, f64::max)
    }
}

/// Largest accepted violation of a row by a point called feasible, relative
/// to the size of the numbers in `a_i x − b_i` (`|b_i| + Σ_j |a_ij x_j|`,
/// their rounding scale): independent of other rows and of the magnitude
/// of the data.
const FEAS: f64 = 1e-9;
/// Multipliers above `-DUAL` count as non-negative (objectives are unit
/// vectors).
const DUAL: f64 = 1e-10;
/// Smallest `a_j·d` that counts as moving toward row `j`.
const STEP: f64 = 1e-12;

/// Bound-shifting tolerance of Harris' ratio test: a step may leave a
/// non-basic row violated by at most this much of the row's magnitude
/// `|b_j| + |a_j x|` (a thousandth of the feasibility check `FEAS`).
const HARRIS: f64 = 1e-12;

/// Harris' two-pass ratio test. Pass 1 finds the longest step `t_max` that
/// keeps every row within `HARRIS` of its bound; pass 2 picks, among the rows
/// whose ratio is at most `t_max`, the one with the largest `a_j·d` (the
/// best-conditioned pivot). Returns `(usize::MAX, ∞)` when no row blocks.
fn ratio_harris(
    slack: &[f64],
    shift: &[f64],
    ad: &[f64],
    in_basis: &[bool],
    thr: f64,
) -> (usize, f64) {
    let mut tmax = f64::INFINITY;
    for j in 0..ad.len() {
        let adj = ad[j];
        if adj <= thr || in_basis[j] {
            continue;
        }
        let t = (slack[j].max(0.0) + HARRIS * shift[j]) / adj;
        if t < tmax {
            tmax = t;
        }
    }
    if tmax == f64::INFINITY {
        return (usize::MAX, f64::INFINITY);
    }
    let (mut jbest, mut tbest, mut abest) = (usize::MAX, f64::INFINITY, 0.0);
    for j in 0..ad.len() {
        let adj = ad[j];
        if adj <= thr || in_basis[j] {
            continue;
        }
        let t = slack[j].max(0.0) / adj;
        if t <= tmax && adj > abest {
            (jbest, tbest, abest) = (j, t, adj);
        }
    }
    (jbest, tbest)
}

/// The textbook ratio test with Bland's rule (smallest index among the
/// minimal ratios), used after a degenerate step so that the method cannot
/// cycle.
fn ratio_bland(slack: &[f64], ad: &[f64], in_basis: &[bool], thr: f64) -> (usize, f64) {
    let (mut jmin, mut tmin) = (usize::MAX, f64::INFINITY);
    for j in 0..ad.len() {
        let adj = ad[j];
        if adj <= thr || in_basis[j] {
            continue;
        }
        let t = slack[j].max(0.0) / adj;
        if t < tmin - 1e-15 {
            (jmin, tmin) = (j, t);
        }
    }
    (jmin, tmin)
}

/// Inverse of an `n × n` row-major matrix by Gauss–Jordan with partial
/// pivoting; `None` if a pivot is below `1e-11` (the basis is numerically
/// singular).
fn invert(m: &[f64], n: usize) -> Option<Vec<f64>> {
    let mut a = m.to_vec();
    let mut inv = vec![0.0; n * n];
    for i in 0..n {
        inv[i * n + i] = 1.0;
    }
    for col in 0..n {
        let mut piv = col;
        for r in col + 1..n {
            if a[r * n + col].abs() > a[piv * n + col].abs() {
                piv = r;
            }
        }
        let p = a[piv * n + col];
        if p.abs() < 1e-11 {
            return None;
        }
        if piv != col {
            for j in 0..n {
                a.swap(piv * n + j, col * n + j);
                inv.swap(piv * n + j, col * n + j);
            }
        }
        let s = 1.0 / p;
        for j in 0..n {
            a[col * n + j] *= s;
            inv[col * n + j] *= s;
        }
        for r in 0..n {
            if r != col {
                let f = a[r * n + col];
                if f != 0.0 {
                    for j in 0..n {
                        a[r * n + j] -= f * a[col * n + j];
                        inv[r * n + j] -= f * inv[col * n + j];
                    }
                }
            }
        }
    }
    Some(inv)
}

/// Row-by-row primal feasibility up to `tol` of each row's rounding scale
/// `|b_i| + Σ_j |a_ij x_j|`.
pub(crate) fn feasible_rel(rows: &Rows, x: &[f64], tol: f64) -> bool {
    (0..rows.len()).all(|i| {
        let (mut ax, mut mag) = (0.0, 0.0);
        for (a, xj) in rows.row(i).iter().zip(x) {
            let v = a * xj;
            ax += v;
            mag += v.abs();
        }
        let b = rows.b[i];
        ax - b <= tol * (b.abs() + mag)
    })
}

fn feasible(rows: &Rows, x: &[f64]) -> bool {
    feasible_rel(rows, x, FEAS)
}

/// Walks from the feasible point `x0` to a vertex, never decreasing `cᵀx`.
/// Returns the vertex's active rows, or an unbounded ray.
fn crash(rows: &Rows, c: &[f64], x0: &[f64]) -> Result<(Vec<f64>, Vec<usize>), Outcome> {
    let n = rows.n;
    let mut x = x0.to_vec();
    let mut active: Vec<usize> = Vec::with_capacity(n);
    // Orthonormal basis of the span of the active rows.
    let mut q: Vec<Vec<f64>> = Vec::with_capacity(n);
    let mut ad = vec![0.0; rows.len()];
    // A x, updated along each step (`x` moves by `t d`, so `A x` by `t A d`).
    let mut ax = vec![0.0; rows.len()];
    rows.mul(&x, &mut ax);
    let project = |v: &mut Vec<f64>, q: &[Vec<f64>]| {
        for _ in 0..2 {
            for qk in q {
                let s = dot(v.iter(), qk);
                for (vi, qi) in v.iter_mut().zip(qk) {
                    *vi -= s * qi;
                }
            }
        }
    };
    while active.len() < n {
        let mut d = c.to_vec();
        project(&mut d, &q);
        let dn = dot(&d, &d).sqrt();
        let cn = dot(c, c).sqrt().max(1e-300);
        let mut free_dir = false;
        if dn <= 1e-10 * cn {
            // c lies in the active span: move along any null-space direction.
            free_dir = true;
            let mut best = Vec::new();
            let mut best_n = 0.0;
            for j in 0..n {
                let mut e = vec![0.0; n];
                e[j] = 1.0;
                project(&mut e, &q);
                let en = dot(&e, &e).sqrt();
                if en > best_n {
                    best_n = en;
                    best = e;
                }
            }
            if best_n < 1e-8 {
                return Err(Outcome::Failed);
            }
            d = best;
        }
        let dnorm = dot(&d, &d).sqrt();
        let mut hit = None;
        for attempt in 0..2 {
            if attempt == 1 {
                if !free_dir {
                    break;
                }
                for v in d.iter_mut() {
                    *v = -*v;
                }
            }
            let mut tmin = f64::INFINITY;
            let mut jmin = usize::MAX;
            rows.mul(&d, &mut ad);
            for j in 0..rows.len() {
                let adj = ad[j];
                if adj > STEP * dnorm {
                    let t = (rows.b[j] - ax[j]).max(0.0) / adj;
                    if t < tmin {
                        tmin = t;
                        jmin = j;
                    }
                }
            }
            if jmin != usize::MAX {
                hit = Some((tmin, jmin));
                break;
            }
        }
        let Some((t, j)) = hit else {
            if free_dir {
                // A line in the feasible set: no vertex exists.
                return Err(Outcome::Failed);
            }
            return Err(Outcome::Unbounded { x, d });
        };
        for (xi, di) in x.iter_mut().zip(&d) {
            *xi += t * di;
        }
        for (axi, adi) in ax.iter_mut().zip(&ad) {
            *axi += t * adi;
        }
        let mut v = rows.row(j).to_vec();
        project(&mut v, &q);
        let vn = dot(&v, &v).sqrt();
        if vn < 1e-9 {
            return Err(Outcome::Failed);
        }
        for vi in v.iter_mut() {
            *vi /= vn;
        }
        q.push(v);
        active.push(j);
    }
    Ok((x, active))
}

/// $\max c^\top x$ over `rows`, from the first basis in `warm` whose vertex
/// is feasible, or else from the feasible point `x0`. Stops early at a
/// vertex whose value exceeds `stop_above` (pass `f64::INFINITY` to solve to
/// optimality).
pub(crate) fn maximize(
    rows: &Rows,
    c: &[f64],
    x0: &[f64],
    warm: &[&[usize]],
    stop_above: f64,
) -> Outcome {
    let n = rows.n;
    let m = rows.len();
    if m < n {
        // Fewer rows than variables: unbounded or a line; let callers fall back.
        return Outcome::Failed;
    }
    let mut basis: Vec<usize> = Vec::new();
    for w in warm {
        if w.len() != n || w.iter().any(|&j| j >= m) {
            continue;
        }
        let mb: Vec<f64> = w.iter().flat_map(|&j| rows.row(j).iter().copied()).collect();
        if let Some(inv) = invert(&mb, n) {
            let x: Vec<f64> =
                (0..n).map(|r| (0..n).map(|k| inv[r * n + k] * rows.b[w[k]]).sum()).collect();
            if feasible(rows, &x) {
                basis = w.to_vec();
                break;
            }
        }
    }
    if basis.is_empty() {
        match crash(rows, c, x0) {
            Ok((_, b)) => basis = b,
            Err(o) => return o,
        }
    }
    SCRATCH.with(|cell| {
        let mut guard = cell.borrow_mut();
        let sc = &mut *guard;
        sc.reset(m);
        pivot(rows, c, basis, stop_above, sc)
    })
}

/// The `m`-sized buffers of [`maximize`], reused across calls on a thread.
#[derive(Default)]
struct Scratch {
    in_basis: Vec<bool>,
    slack: Vec<f64>,
    ad: Vec<f64>,
    shift: Vec<f64>,
}

impl Scratch {
    fn reset(&mut self, m: usize) {
        self.in_basis.clear();
        self.in_basis.resize(m, false);
        for v in [&mut self.slack, &mut self.ad, &mut self.shift] {
            v.clear();
            v.resize(m, 0.0);
        }
    }
}

thread_local! {
    static SCRATCH: std::cell::RefCell<Scratch> = std::cell::RefCell::new(Scratch::default());
}

/// The pivoting loop of [`maximize`] from the vertex basis `basis`.
fn pivot(
    rows: &Rows,
    c: &[f64],
    mut basis: Vec<usize>,
    stop_above: f64,
    sc: &mut Scratch,
) -> Outcome {
    let n = rows.n;
    let m = rows.len();
    let Scratch { in_basis, slack, ad, shift } = sc;
    for &j in &basis {
        in_basis[j] = true;
    }
    let mut bland = false;
    let max_iter = 50 * n + 4 * m + 100;
    let mut mb = vec![0.0; n * n];
    let mut d = vec![0.0; n];
    let mut x = vec![0.0; n];
    let mut y = vec![0.0; n];
    let mut w = vec![0.0; n];
    // Slacks b − A x (`slack`), updated along each step and recomputed
    // every few pivots; `ad` holds A d of the current step.
    let mut stale = 0usize;
    // The basis inverse, refactorized every `REFACTOR` pivots and updated
    // in between (a row of the basis replaced: Sherman–Morrison).
    const REFACTOR: usize = 24;
    let mut inv: Vec<f64> = Vec::new();
    let mut since = REFACTOR;
    for _ in 0..max_iter {
        if since >= REFACTOR {
            for (k, &j) in basis.iter().enumerate() {
                mb[k * n..(k + 1) * n].copy_from_slice(rows.row(j));
            }
            let Some(fresh) = invert(&mb, n) else {
                return Outcome::Failed;
            };
            inv = fresh;
            since = 0;
        }
        // x = M⁻¹ b_B, y = M⁻ᵀ c.
        for r in 0..n {
            let mut v = 0.0;
            for k in 0..n {
                v += inv[r * n + k] * rows.b[basis[k]];
            }
            x[r] = v;
        }
        if stale == 0 {
            rows.mul(&x, slack);
            for (s, b) in slack.iter_mut().zip(&rows.b) {
                *s = b - *s;
            }
            stale = 16;
        } else {
            stale -= 1;
        }
        if dot(c, &x) > stop_above && feasible(rows, &x) {
            return Outcome::Reached { x, basis };
        }
        for k in 0..n {
            let mut v = 0.0;
            for r in 0..n {
                v += inv[r * n + k] * c[r];
            }
            y[k] = v;
        }
        // Leaving row: most negative multiplier (Dantzig), or the smallest
        // row index with a negative one (Bland) after a degenerate step.
        let mut leave = None;
        for k in 0..n {
            if y[k] < -DUAL {
                match leave {
                    None => leave = Some(k),
                    Some(l) => {
                        let better = if bland { basis[k] < basis[l] } else { y[k] < y[l] };
                        if better {
                            leave = Some(k);
                        }
                    }
                }
            }
        }
        let Some(k) = leave else {
            if !feasible(rows, &x) {
                return Outcome::Failed;
            }
            let value = dot(c, &x);
            return Outcome::Optimal { x, basis, value, y };
        };
        for r in 0..n {
            d[r] = -inv[r * n + k];
        }
        let dn = dot(&d, &d).sqrt();
        rows.mul(&d, ad);
        let thr = STEP * dn;
        let (jmin, tmin) = if bland {
            ratio_bland(slack, ad, in_basis, thr)
        } else {
            for j in 0..m {
                shift[j] = rows.b[j].abs() + (rows.b[j] - slack[j]).abs();
            }
            ratio_harris(slack, shift, ad, in_basis, thr)
        };
        if jmin == usize::MAX {
            if !feasible(rows, &x) {
                return Outcome::Failed;
            }
            return Outcome::Unbounded { x, d: d.clone() };
        }
        if tmin * dn <= 1e-13 {
            bland = true;
        }
        for j in 0..m {
            slack[j] -= tmin * ad[j];
        }
        in_basis[basis[k]] = false;
        in_basis[jmin] = true;
        basis[k] = jmin;
        // Update the inverse: row k of the basis matrix becomes a_jmin.
        // With w = a_jmin M⁻¹ (w_k = −a_jmin·d), the new inverse is
        // M⁻¹ − M⁻¹e_k (w − e_k)/w_k.
        let aj = rows.row(jmin);
        for c2 in 0..n {
            let mut v = 0.0;
            for r in 0..n {
                v += aj[r] * inv[r * n + c2];
            }
            w[c2] = v;
        }
        let wk = w[k];
        if wk.abs() < 1e-8 || since + 1 >= REFACTOR {
            since = REFACTOR;
            continue;
        }
        w[k] -= 1.0;
        for r in 0..n {
            let u = inv[r * n + k] / wk;
            if u != 0.0 {
                for c2 in 0..n {
                    inv[r * n + c2] -= u * w[c2];
                }
            }
        }
        since += 1;
    }
    Outcome::Failed
}

/// A Chebyshev centre of `rows` by the vertex simplex:
/// $\max\{r : a_i^\top x + r \le b_i,\ r \le R\}$ from the feasible start
/// $(0, \min_i b_i - 1)$.
/// `None` without a certified answer or when the radius is not positive.
pub(crate) fn chebyshev_point(rows: &Rows) -> Option<Vec<f64>> {
    let (m, n) = (rows.len(), rows.n);
    let cap = 1.0 + rows.b.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let mut lifted = Rows::new(n + 1);
    let mut r = vec![0.0; n + 1];
    for i in 0..m {
        r[..n].copy_from_slice(rows.row(i));
        r[n] = 1.0;
        lifted.push(&r, rows.b[i]);
    }
    r.fill(0.0);
    r[n] = 1.0;
    lifted.push(&r, cap);
    r[n] = -1.0;
    lifted.push(&r, cap);
    let mut x0 = vec![0.0; n + 1];
    x0[n] = rows.b.iter().fold(f64::INFINITY, |a, &v| a.min(v)).min(cap) - 1.0;
    if x0[n] < -cap {
        return None;
    }
    let mut c = vec![0.0; n + 1];
    c[n] = 1.0;
    match maximize(&lifted, &c, &x0, &[], f64::INFINITY) {
        Outcome::Optimal { x, value, .. } if value > 0.0 => Some(x[..n].to_vec()),
        _ => None,
    }
}

/// A power of two close to `v` (`1` for zero or non-finite `v`), clamped to
/// the normal range. Scaling by it is exact in binary floating point.
pub(crate) fn pow2_near(v: f64) -> f64 {
    if !(v.is_finite() && v > 0.0) {
        return 1.0;
    }
    let e = v.log2().round().clamp(-1000.0, 1000.0) as i32;
    2f64.powi(e)
}

#[cfg(test)]
mod tests;
