//! Projection onto coordinates: $\pi_D(P) = \{x_D : x \in P\}$.
//!
//! This module owns [`Polytope::project`], Fourier–Motzkin elimination with
//! Chernikov's history pruning (the "Imbert/Chernikov acceleration") and LP
//! clean-up by [`Polytope::remove_redundant`]'s Clarkson algorithm. It is the
//! hot path of the invariant-set recursion $\mathrm{Pre}(\Omega)$ (paper
//! eq. 13), which projects a $(z, u)$ polytope onto $z$.
//!
//! It also owns [`Polytope::support_points`], the batch of support LPs
//! $\max\{d_j^\top x : A x \le b\}$ (value and maximizer) by the certified
//! warm-started dense simplex, which the invariant-set recursions use to test
//! the rows of a projection against a set (the containment step of
//! $\Omega \subseteq \mathrm{Pre}(\Omega)$).

use super::redundancy::{Interior, Irredundant};
use super::simplex::{self, Outcome, Rows};
use crate::error::{Error, Result};
use crate::lp::{LpEngine, LpSolver, LpStatus};
use crate::polytope::Polytope;
use crate::tol::Tol;
use faer::{Col, Mat, MatRef};

/// Coefficients of the eliminated variable below this count as zero.
const ZERO_COEF: f64 = 1e-12;
/// Combined rows with a norm below this are `0ᵀx ≤ rhs`.
const ZERO_NORM: f64 = 1e-10;
/// Superset pruning of histories is quadratic in the row count; above this
/// many rows it is left to the LP clean-up.
const SUPERSET_MAX: usize = 1500;

/// The rows of the current system with their Chernikov histories (bit sets
/// over the rows of the irredundant input).
struct System {
    /// Full width (the input dimension); eliminated columns are zero.
    n: usize,
    a: Vec<f64>,
    b: Vec<f64>,
    /// `words` u64 per row.
    hist: Vec<u64>,
    words: usize,
}

impl System {
    fn len(&self) -> usize {
        self.b.len()
    }
    fn row(&self, i: usize) -> &[f64] {
        &self.a[i * self.n..(i + 1) * self.n]
    }
    fn h(&self, i: usize) -> &[u64] {
        &self.hist[i * self.words..(i + 1) * self.words]
    }
    fn retain(&mut self, keep: &[usize]) {
        let (n, w) = (self.n, self.words);
        let mut a = Vec::with_capacity(keep.len() * n);
        let mut b = Vec::with_capacity(keep.len());
        let mut h = Vec::with_capacity(keep.len() * w);
        for &i in keep {
            a.extend_from_slice(self.row(i));
            b.push(self.b[i]);
            h.extend_from_slice(self.h(i));
        }
        self.a = a;
        self.b = b;
        self.hist = h;
    }
    /// The rows restricted to columns `cols`, as a polytope (rows are already
    /// unit vectors there because the other columns are zero).
    fn polytope(&self, cols: &[usize]) -> Polytope {
        let m = self.len();
        let a = Mat::from_fn(m, cols.len(), |i, j| self.row(i)[cols[j]]);
        let b = Col::from_fn(m, |i| self.b[i]);
        Polytope::from_raw(a, b)
    }
}

fn popcount(h: &[u64]) -> u32 {
    h.iter().map(|w| w.count_ones()).sum()
}

fn subset(a: &[u64], b: &[u64]) -> bool {
    a.iter().zip(b).all(|(x, y)| x & !y == 0)
}

impl Polytope {
    /// The projection $\{x_{\text{dims}} : x \in P\}$ onto the coordinates
    /// `dims` (in that order), irredundant.
    ///
    /// # Algorithm
    /// Fourier–Motzkin elimination (Dantzig & Eaves 1973) of the other
    /// coordinates, after redundancy removal of $P$:
    /// - each step eliminates the coordinate with the fewest
    ///   positive × negative row pairs (greedy order);
    /// - every row carries its history, the set of input rows it combines;
    ///   after $k$ eliminations a combination whose history has more than
    ///   $k + 1$ rows is redundant and never formed (Chernikov's rule, the
    ///   first of Imbert's acceleration theorems), and a row whose history
    ///   strictly contains another row's is dropped (Kohler's rule);
    /// - when the system grows beyond `max(4m, 256)` rows, and always at the
    ///   end, it is cleaned by [`Polytope::remove_redundant`] (Clarkson).
    ///
    /// The result is exact (up to rounding) for any input, bounded or not;
    /// the empty set projects to [`Polytope::empty`].
    ///
    /// # Tolerance
    /// As [`Polytope::remove_redundant`]: rows within `tol` of being implied
    /// are dropped, so the result may exceed the true projection by `tol`.
    ///
    /// # Errors
    /// [`crate::Error::Lp`] if an LP fails.
    ///
    /// # Panics
    /// If `dims` is empty, repeats an index or names one out of range.
    #[track_caller]
    pub fn project(&self, dims: &[usize], tol: Tol) -> Result<Polytope> {
        check_dims(self.dim(), dims);
        if dims.len() == self.dim() {
            // A permutation of the coordinates.
            let perm =
                Mat::from_fn(self.dim(), self.dim(), |i, j| if dims[i] == j { 1.0 } else { 0.0 });
            return self.preimage(perm.transpose()).remove_redundant(tol);
        }
        if dims.len() == 2 {
            match self.project_2d_by_lps(dims, tol) {
                Ok(Some(p)) => return p.remove_redundant(tol),
                Ok(None) | Err(Error::Lp { .. }) => {}
                Err(e) => return Err(e),
            }
        } else if dims.len() > 2 {
            match self.project_by_shadow(dims, tol) {
                // The shadow's facet test can keep a row that only touches
                // the projection (weakly redundant, by a margin below the
                // tolerance); the same redundancy pass as the other paths
                // removes it.
                Ok(Some(p)) => return p.remove_redundant(tol),
                Ok(None) | Err(Error::Lp { .. }) => {}
                Err(e) => return Err(e),
            }
        }
        self.project_fm(dims, tol)
    }

    /// [`Polytope::project`] by Fourier–Motzkin only (the reference path for
    /// tests and benchmarks, and `project`'s fallback when the LP-based
    /// paths cannot answer).
    ///
    /// # Errors
    /// As [`Polytope::project`].
    ///
    /// # Panics
    /// As [`Polytope::project`].
    #[doc(hidden)]
    #[track_caller]
    pub fn project_fm(&self, dims: &[usize], tol: Tol) -> Result<Polytope> {
        let n = self.dim();
        assert!(!dims.is_empty(), "project: no coordinates to keep");
        let mut seen = vec![false; n];
        for &d in dims {
            assert!(d < n, "project: coordinate {d} out of range");
            assert!(!seen[d], "project: coordinate {d} repeated");
            seen[d] = true;
        }
        let kd = dims.len();
        let (rows, interior) = match self.irredundant_rows_from(tol, LpEngine::Simplex, None)? {
            (Irredundant::Empty, _) => return Ok(Polytope::empty(kd)),
            (Irredundant::Rows(r), i) => (r, i),
        };
        // A ball inside P projects to a ball of the same radius inside every
        // intermediate projection: the clean-ups need no Chebyshev LP.
        let hint_for = |cols: &[usize]| {
            interior.as_ref().map(|i| Interior {
                center: cols.iter().map(|&j| i.center[j]).collect(),
                radius: i.radius,
            })
        };
        let m0 = rows.len();
        let words = m0.div_ceil(64);
        let mut sys = System { n, a: Vec::new(), b: Vec::new(), hist: Vec::new(), words };
        for (t, &i) in rows.iter().enumerate() {
            sys.a.extend((0..n).map(|j| self.a()[(i, j)]));
            sys.b.push(self.b()[i]);
            let mut h = vec![0u64; words];
            h[t / 64] |= 1 << (t % 64);
            sys.hist.extend_from_slice(&h);
        }
        let mut remaining: Vec<usize> = (0..n).filter(|j| !seen[*j]).collect();
        let clean_at = (4 * m0).max(256);
        let mut k = 0;
        while !remaining.is_empty() {
            // Greedy order: fewest positive × negative pairs.
            let (pos_e, e) = remaining
                .iter()
                .enumerate()
                .map(|(p, &e)| {
                    let (mut np, mut nn) = (0usize, 0usize);
                    for i in 0..sys.len() {
                        let v = sys.row(i)[e];
                        if v > ZERO_COEF {
                            np += 1;
                        } else if v < -ZERO_COEF {
                            nn += 1;
                        }
                    }
                    (np * nn, p, e)
                })
                .min()
                .map(|(_, p, e)| (p, e))
                .expect("remaining is non-empty");
            remaining.remove(pos_e);
            k += 1;
            match eliminate(&sys, e, k) {
                Some(next) => sys = next,
                None => return Ok(Polytope::empty(kd)),
            }
            if sys.len() <= SUPERSET_MAX {
                prune_supersets(&mut sys);
            }
            if !remaining.is_empty() && sys.len() > clean_at {
                let mut cols: Vec<usize> = dims.to_vec();
                cols.extend_from_slice(&remaining);
                let hint = hint_for(&cols);
                match sys.polytope(&cols).irredundant_rows_from(
                    tol,
                    LpEngine::Simplex,
                    hint.as_ref(),
                )? {
                    (Irredundant::Empty, _) => return Ok(Polytope::empty(kd)),
                    (Irredundant::Rows(r), _) => sys.retain(&r),
                }
            }
        }
        if sys.len() == 0 {
            // No constraint survives: the projection is the whole space.
            return Ok(Polytope::from_raw(Mat::zeros(1, kd), Col::zeros(1)));
        }
        let out = sys.polytope(dims);
        let hint = hint_for(dims);
        match out.irredundant_rows_from(tol, LpEngine::Simplex, hint.as_ref())? {
            (Irredundant::Empty, _) => Ok(Polytope::empty(kd)),
            (Irredundant::Rows(r), _) => Ok(out.select_rows(&r)),
        }
    }
}

#[track_caller]
fn check_dims(n: usize, dims: &[usize]) {
    assert!(!dims.is_empty(), "project: no coordinates to keep");
    let mut seen = vec![false; n];
    for &d in dims {
        assert!(d < n, "project: coordinate {d} out of range");
        assert!(!seen[d], "project: coordinate {d} repeated");
        seen[d] = true;
    }
}

/// A Chebyshev centre by the dense simplex: $\max\{r : a_i^\top x + r \le b_i,\ r \le R\}$
/// from the feasible point $(0, \min_i b_i - 1)$; `None` without a certified
/// answer or when the radius is not positive (thin or empty sets go to
/// clarabel).
fn interior_by_simplex(p: &Polytope) -> Option<Vec<f64>> {
    let (m, n) = (p.nrows(), p.dim());
    let cap = 1.0 + p.b().iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let mut rows = Rows::new(n + 1);
    let mut r = vec![0.0; n + 1];
    for i in 0..m {
        for j in 0..n {
            r[j] = p.a()[(i, j)];
        }
        r[n] = 1.0;
        rows.push(&r, p.b()[i]);
    }
    r.fill(0.0);
    r[n] = 1.0;
    rows.push(&r, cap);
    r[n] = -1.0;
    rows.push(&r, cap);
    let mut x0 = vec![0.0; n + 1];
    x0[n] = p.b().iter().fold(f64::INFINITY, |a, &v| a.min(v)).min(cap) - 1.0;
    if x0[n] < -cap {
        return None;
    }
    let mut c = vec![0.0; n + 1];
    c[n] = 1.0;
    match simplex::maximize(&rows, &c, &x0, &[], f64::INFINITY) {
        Outcome::Optimal { x, value, .. } if value > 0.0 => Some(x[..n].to_vec()),
        _ => None,
    }
}

/// Repeated support LPs over one polytope: the certified dense simplex from
/// an interior point, warm-started from the previous optimal basis, with
/// clarabel as fallback.
struct SupportOracle<'a> {
    p: &'a Polytope,
    rows: Rows,
    x0: Option<Vec<f64>>,
    basis: Option<Vec<usize>>,
    fallback: Option<LpSolver>,
}

impl<'a> SupportOracle<'a> {
    fn new(p: &'a Polytope) -> Self {
        let n = p.dim();
        let x0 = interior_by_simplex(p);
        let mut rows = Rows::new(n);
        if x0.is_some() {
            let mut r = vec![0.0; n];
            for i in 0..p.nrows() {
                for (j, rj) in r.iter_mut().enumerate() {
                    *rj = p.a()[(i, j)];
                }
                rows.push(&r, p.b()[i]);
            }
        }
        SupportOracle { p, rows, x0, basis: None, fallback: None }
    }

    /// $\max c^\top x$: `Some((value, maximizer))`, `None` if unbounded.
    fn max(&mut self, c: &[f64]) -> Result<Option<(f64, Col<f64>)>> {
        let n = self.p.dim();
        if let Some(x0) = &self.x0 {
            let warm: Vec<&[usize]> = self.basis.as_deref().into_iter().collect();
            match simplex::maximize(&self.rows, c, x0, &warm, f64::INFINITY) {
                Outcome::Optimal { x, basis, value, .. } => {
                    self.basis = Some(basis);
                    return Ok(Some((value, Col::from_fn(n, |i| x[i]))));
                }
                Outcome::Unbounded { .. } => return Ok(None),
                Outcome::Reached { .. } | Outcome::Failed => {}
            }
        }
        let p = self.p;
        let lp = self.fallback.get_or_insert_with(|| LpSolver::new(p.a(), p.b()));
        let neg = Col::from_fn(n, |i| -c[i]);
        let s = lp.minimize(neg.as_ref());
        match s.status {
            LpStatus::Optimal => Ok(Some((-s.value, s.x))),
            LpStatus::Unbounded => Ok(None),
            LpStatus::Infeasible => Err(Error::Empty),
            status => Err(Error::Lp { status }),
        }
    }
}

impl Polytope {
    /// Support values $h_P(d_j) = \max\{d_j^\top x : x \in P\}$ in the
    /// columns $d_j$ of `dirs`, each with a maximizer (`None` and `+∞` when
    /// $P$ is unbounded along $d_j$).
    ///
    /// # Algorithm
    /// One interior point by a Chebyshev LP, then one dense-simplex LP per
    /// direction warm-started from the previous optimal basis. Every simplex
    /// answer is certified (primal feasibility row by row, non-negative
    /// multipliers); a direction whose certificate fails, and every direction
    /// of a set without a strictly interior point, goes to clarabel
    /// ([`crate::lp::LpSolver`]), whose optimal points are re-checked too.
    ///
    /// # Errors
    /// [`Error::Empty`] if $P$ is empty (clarabel's infeasibility
    /// certificate), [`Error::NonFinite`] for a non-finite direction,
    /// [`Error::Lp`] if clarabel fails where the simplex did.
    ///
    /// # Panics
    /// If `dirs.nrows() != self.dim()`.
    #[track_caller]
    #[allow(clippy::type_complexity)]
    pub fn support_points(
        &self,
        dirs: MatRef<'_, f64>,
    ) -> Result<(Vec<f64>, Vec<Option<Col<f64>>>)> {
        let n = self.dim();
        assert_eq!(dirs.nrows(), n, "support_points: directions have the wrong dimension");
        let k = dirs.ncols();
        let mut values = Vec::with_capacity(k);
        let mut points = Vec::with_capacity(k);
        let mut oracle = SupportOracle::new(self);
        let mut c = vec![0.0; n];
        for j in 0..k {
            for (i, ci) in c.iter_mut().enumerate() {
                *ci = dirs[(i, j)];
            }
            if !c.iter().all(|v| v.is_finite()) {
                return Err(Error::NonFinite { what: "direction", row: 0, col: j });
            }
            match oracle.max(&c)? {
                Some((v, x)) => {
                    values.push(v);
                    points.push(Some(x));
                }
                None => {
                    values.push(f64::INFINITY);
                    points.push(None);
                }
            }
        }
        Ok((values, points))
    }

    /// The projection onto two coordinates by LPs whose number follows the
    /// output (the polygon's edges): `None` when it does not apply (no
    /// strictly interior point, an unbounded or flat projection, or a walk
    /// that does not close), so that the caller falls back to
    /// Fourier–Motzkin.
    ///
    /// Starting from the maximizers of three directions, each edge
    /// $[v_1, v_2]$ of the current inner polygon is tested by the support LP
    /// in its outward unit normal $\nu$: if $h(\nu) \le \nu^\top v_1 +
    /// \epsilon$ the edge lies on a facet (row $\nu^\top y \le h(\nu)$, a
    /// support value, hence valid); otherwise the maximizer is a new vertex
    /// and the edge is split. Every row is a support value and every edge of
    /// the final polygon is certified by one, so the rows describe the
    /// projection up to $\epsilon$ = `tol.abs`/10. It takes $2f - 3$ LPs for
    /// $f$ facets.
    fn project_2d_by_lps(&self, dims: &[usize], tol: Tol) -> Result<Option<Polytope>> {
        let n = self.dim();
        let mut oracle = SupportOracle::new(self);
        if oracle.x0.is_none() {
            // Empty, thin or numerically awkward: Fourier–Motzkin decides.
            return Ok(None);
        }
        let eps = 0.1 * tol.abs;
        let mut lift = vec![0.0; n];
        let mut support = |d: [f64; 2]| -> Result<Option<(f64, [f64; 2])>> {
            lift.fill(0.0);
            lift[dims[0]] = d[0];
            lift[dims[1]] = d[1];
            Ok(oracle.max(&lift)?.map(|(v, x)| (v, [x[dims[0]], x[dims[1]]])))
        };
        let mut verts: Vec<[f64; 2]> = Vec::new();
        for k in 0..3 {
            let t = std::f64::consts::TAU * (k as f64) / 3.0 + 0.1;
            match support([t.cos(), t.sin()])? {
                Some((_, v)) => verts.push(v),
                None => return Ok(None),
            }
        }
        let area = (verts[1][0] - verts[0][0]) * (verts[2][1] - verts[0][1])
            - (verts[1][1] - verts[0][1]) * (verts[2][0] - verts[0][0]);
        let span = verts.iter().fold(1.0f64, |m, v| m.max(v[0].abs()).max(v[1].abs()));
        if area <= 1e-9 * span * span {
            return Ok(None);
        }
        // Counter-clockwise: area > 0. A stack of open edges (v1, v2).
        let mut open: Vec<([f64; 2], [f64; 2])> =
            vec![(verts[0], verts[1]), (verts[1], verts[2]), (verts[2], verts[0])];
        let mut rows: Vec<([f64; 2], f64)> = Vec::new();
        let limit = 4 * self.nrows() + 64;
        let mut lps = 0usize;
        while let Some((v1, v2)) = open.pop() {
            let (ex, ey) = (v2[0] - v1[0], v2[1] - v1[1]);
            let len = (ex * ex + ey * ey).sqrt();
            if len <= 1e-12 * span {
                continue;
            }
            let nu = [ey / len, -ex / len];
            lps += 1;
            if lps > limit {
                return Ok(None);
            }
            let Some((h, v)) = support(nu)? else { return Ok(None) };
            let base = nu[0] * v1[0] + nu[1] * v1[1];
            if h <= base + eps * (1.0 + base.abs()) {
                rows.push((nu, h));
            } else {
                open.push((v, v2));
                open.push((v1, v));
            }
        }
        if rows.len() < 3 {
            return Ok(None);
        }
        let a = Mat::from_fn(rows.len(), 2, |i, j| rows[i].0[j]);
        let b = Col::from_fn(rows.len(), |i| rows[i].1);
        Ok(Some(Polytope::from_raw(a, b)))
    }
}

/// One Fourier–Motzkin step on column `e`, the `k`-th elimination. `None`
/// when a combination reads `0 ≤ rhs < 0` (the set is empty).
fn eliminate(sys: &System, e: usize, k: usize) -> Option<System> {
    let (n, w) = (sys.n, sys.words);
    let (mut pos, mut neg) = (Vec::new(), Vec::new());
    let mut out = System { n, a: Vec::new(), b: Vec::new(), hist: Vec::new(), words: w };
    let scale = sys.b.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    for i in 0..sys.len() {
        let v = sys.row(i)[e];
        if v > ZERO_COEF {
            pos.push(i);
        } else if v < -ZERO_COEF {
            neg.push(i);
        } else {
            let start = out.a.len();
            out.a.extend_from_slice(sys.row(i));
            out.a[start + e] = 0.0;
            out.b.push(sys.b[i]);
            out.hist.extend_from_slice(sys.h(i));
        }
    }
    let limit = (k + 1) as u32;
    let mut h = vec![0u64; w];
    let mut r = vec![0.0; n];
    for &p in &pos {
        let (ap, bp, hp) = (sys.row(p), sys.b[p], sys.h(p));
        let lp = ap[e];
        for &q in &neg {
            let hq = sys.h(q);
            let mut cnt = 0;
            for t in 0..w {
                h[t] = hp[t] | hq[t];
                cnt += h[t].count_ones();
            }
            if cnt > limit {
                continue;
            }
            let aq = sys.row(q);
            let lq = -aq[e];
            let mut nrm = 0.0;
            for j in 0..n {
                r[j] = lq * ap[j] + lp * aq[j];
                nrm += r[j] * r[j];
            }
            r[e] = 0.0;
            let rhs = lq * bp + lp * sys.b[q];
            let nrm = (nrm - (lq * ap[e] + lp * aq[e]).powi(2)).max(0.0).sqrt();
            if nrm <= ZERO_NORM {
                if rhs < -ZERO_NORM * scale {
                    return None;
                }
                continue;
            }
            out.a.extend(r.iter().map(|v| v / nrm));
            out.b.push(rhs / nrm);
            out.hist.extend_from_slice(&h);
        }
    }
    Some(out)
}

/// Drops rows whose history strictly contains another row's, and all but
/// the tightest of rows with equal histories.
fn prune_supersets(sys: &mut System) {
    let m = sys.len();
    let pc: Vec<u32> = (0..m).map(|i| popcount(sys.h(i))).collect();
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by_key(|&i| pc[i]);
    let mut dead = vec![false; m];
    for (oi, &i) in order.iter().enumerate() {
        for &j in &order[..oi] {
            if dead[j] {
                continue;
            }
            if pc[j] <= pc[i]
                && subset(sys.h(j), sys.h(i))
                && (pc[j] < pc[i] || (sys.b[j] <= sys.b[i] && same_row(sys, i, j)))
            {
                dead[i] = true;
                break;
            }
        }
    }
    if dead.iter().any(|&d| d) {
        let keep: Vec<usize> = (0..m).filter(|&i| !dead[i]).collect();
        sys.retain(&keep);
    }
}

fn same_row(sys: &System, i: usize, j: usize) -> bool {
    sys.row(i).iter().zip(sys.row(j)).all(|(x, y)| (x - y).abs() <= 1e-12)
}

#[cfg(test)]
mod tests;
