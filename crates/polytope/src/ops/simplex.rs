//! A small dense primal simplex for the many tiny LPs of redundancy removal.
//!
//! This module owns one job: $\max_x c^\top x$ subject to $A x \le b$ for a
//! handful of variables ($n \lesssim 12$) and up to a few thousand rows,
//! started from a known feasible point or warm-started from the optimal
//! basis of the previous objective. Clarkson's algorithm and the clean-up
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

/// Result of one simplex run.
#[derive(Debug, Clone)]
pub(crate) enum Outcome {
    /// An optimal vertex `x` (checked primal feasible) with basis rows
    /// `basis` whose multipliers were checked non-negative.
    Optimal { x: Vec<f64>, basis: Vec<usize>, value: f64 },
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

#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Largest accepted violation of a row by a point called feasible (rows are
/// unit vectors, so this is a distance), relative to `1 + |b_i| + ‖x‖`.
const FEAS: f64 = 1e-9;
/// Multipliers above `-DUAL` count as non-negative (objectives are unit
/// vectors).
const DUAL: f64 = 1e-10;
/// Smallest `a_j·d` that counts as moving toward row `j`.
const STEP: f64 = 1e-12;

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

fn feasible(rows: &Rows, x: &[f64]) -> bool {
    let xn = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut ax = vec![0.0; rows.len()];
    rows.mul(x, &mut ax);
    ax.iter().zip(&rows.b).all(|(v, b)| v - b <= FEAS * (1.0 + b.abs() + xn))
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
    let mut ax = vec![0.0; rows.len()];
    let project = |v: &mut Vec<f64>, q: &[Vec<f64>]| {
        for _ in 0..2 {
            for qk in q {
                let s = dot(v, qk);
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
            rows.mul(&x, &mut ax);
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
    let mut in_basis = vec![false; m];
    for &j in &basis {
        in_basis[j] = true;
    }
    let mut bland = false;
    let max_iter = 50 * n + 4 * m + 100;
    let mut mb = vec![0.0; n * n];
    let mut d = vec![0.0; n];
    // Slacks b − A x, updated along each step and recomputed every few
    // pivots; `ad` holds A d of the current step.
    let mut slack = vec![0.0; m];
    let mut ad = vec![0.0; m];
    let mut stale = 0usize;
    for _ in 0..max_iter {
        for (k, &j) in basis.iter().enumerate() {
            mb[k * n..(k + 1) * n].copy_from_slice(rows.row(j));
        }
        let Some(inv) = invert(&mb, n) else {
            return Outcome::Failed;
        };
        // x = M⁻¹ b_B, y = M⁻ᵀ c.
        let x: Vec<f64> =
            (0..n).map(|r| (0..n).map(|k| inv[r * n + k] * rows.b[basis[k]]).sum()).collect();
        if stale == 0 {
            rows.mul(&x, &mut slack);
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
        let y: Vec<f64> = (0..n).map(|k| (0..n).map(|r| inv[r * n + k] * c[r]).sum()).collect();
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
            return Outcome::Optimal { x, basis, value };
        };
        for r in 0..n {
            d[r] = -inv[r * n + k];
        }
        let dn = dot(&d, &d).sqrt();
        let mut tmin = f64::INFINITY;
        let mut jmin = usize::MAX;
        let mut admin = 0.0;
        rows.mul(&d, &mut ad);
        let thr = STEP * dn;
        for j in 0..m {
            let adj = ad[j];
            if adj <= thr || in_basis[j] {
                continue;
            }
            let sj = slack[j].max(0.0);
            if sj > (tmin + 1e-15) * adj {
                continue;
            }
            let t = sj / adj;
            let take = if t < tmin - 1e-15 {
                true
            } else if t <= tmin + 1e-15 {
                if bland { j < jmin } else { adj > admin }
            } else {
                false
            };
            if take {
                tmin = t;
                jmin = j;
                admin = adj;
            }
        }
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
    }
    Outcome::Failed
}

#[cfg(test)]
mod tests {
    use super::*;

    fn box_rows(n: usize, r: f64) -> Rows {
        let mut rows = Rows::new(n);
        for j in 0..n {
            let mut e = vec![0.0; n];
            e[j] = 1.0;
            rows.push(&e, r);
            e[j] = -1.0;
            rows.push(&e, r);
        }
        rows
    }

    #[test]
    fn box_support_matches_closed_form() {
        let rows = box_rows(3, 2.0);
        let c = [0.6, -0.8, 0.0];
        match maximize(&rows, &c, &[0.0; 3], &[], f64::INFINITY) {
            Outcome::Optimal { value, x, .. } => {
                assert!((value - 2.0 * (0.6 + 0.8)).abs() < 1e-12, "{value}");
                assert!(rows.max_violation(&x) < 1e-12);
            }
            o => panic!("{o:?}"),
        }
    }

    #[test]
    fn warm_start_and_unbounded() {
        let rows = box_rows(2, 1.0);
        let Outcome::Optimal { basis, .. } =
            maximize(&rows, &[1.0, 0.0], &[0.0; 2], &[], f64::INFINITY)
        else {
            panic!()
        };
        match maximize(&rows, &[0.0, -1.0], &[0.0; 2], &[&basis], f64::INFINITY) {
            Outcome::Optimal { value, .. } => assert!((value - 1.0).abs() < 1e-12),
            o => panic!("{o:?}"),
        }
        // Half-plane quadrant x ≤ 0, y ≤ 0: max x + y is 0, max −x unbounded.
        let mut q = Rows::new(2);
        q.push(&[1.0, 0.0], 0.0);
        q.push(&[0.0, 1.0], 0.0);
        match maximize(&q, &[-1.0, 0.0], &[-1.0, -1.0], &[], f64::INFINITY) {
            Outcome::Unbounded { d, .. } => {
                assert!(d[0] < 0.0);
                assert!(q.dot_row(0, &d) <= 1e-12 && q.dot_row(1, &d) <= 1e-12);
            }
            o => panic!("{o:?}"),
        }
    }

    /// A degenerate vertex (many rows through one point) must not cycle.
    #[test]
    fn degenerate_pyramid() {
        let n = 3;
        let mut rows = Rows::new(n);
        // Many planes through (0, 0, 1) around the axis, plus z ≥ 0.
        for k in 0..12 {
            let t = k as f64 * std::f64::consts::TAU / 12.0;
            let v = [t.cos(), t.sin(), 1.0];
            let s = dot(&v, &v).sqrt();
            rows.push(&[v[0] / s, v[1] / s, v[2] / s], 1.0 / s);
        }
        rows.push(&[0.0, 0.0, -1.0], 0.0);
        match maximize(&rows, &[0.0, 0.0, 1.0], &[0.0, 0.0, 0.1], &[], f64::INFINITY) {
            Outcome::Optimal { value, .. } => assert!((value - 1.0).abs() < 1e-10),
            o => panic!("{o:?}"),
        }
        match maximize(&rows, &[0.0, 0.0, -1.0], &[0.0, 0.0, 0.1], &[], f64::INFINITY) {
            Outcome::Optimal { value, .. } => assert!(value.abs() < 1e-10),
            o => panic!("{o:?}"),
        }
    }
}
