//! Clarkson's output-sensitive algorithm behind
//! [`Polytope::remove_redundant`]: facets certified without LPs by rays
//! from an interior point (seeded directions, walks within a row's
//! hyperplane), the bounding-box filter, and one LP per remaining row over
//! the facets found so far.

use crate::kernel::dot;
use crate::lp::{LpEngine, LpSolver, LpStatus};
use crate::ops::simplex::{self, Outcome, Rows};
use crate::polytope::Polytope;
use crate::tol::{ROUNDING, Tol};
use faer::{Col, Mat};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Clarkson's LPs over more than `WS_MIN · n` facets go through a working
/// set first.
const WS_MIN: usize = 24;

/// Relative gap between the first and second hit of a ray for the first hit
/// to certify a facet.
const RAY_GAP: f64 = 1e-9;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum St {
    Unknown,
    Facet,
    Kept,
    Redundant,
}

/// An entry of a seeded pseudo-random direction: uniform in $[-1, 1)$,
/// drawn from a generator seeded per polytope (no global state).
pub(super) fn uniform(rng: &mut ChaCha8Rng) -> f64 {
    rng.random::<f64>() * 2.0 - 1.0
}

/// First row hit by the ray `c + t d` (`t > 0`) among rows with `live[k]`,
/// if it is hit strictly first. `s` holds the slacks `b − A c`.
pub(super) fn shoot(rows: &Rows, s: &[f64], live: &[bool], d: &[f64]) -> Option<usize> {
    let mut hits = FirstHits::new();
    let dn = dot(d, d).sqrt();
    let mut ads = vec![0.0; rows.len()];
    rows.mul(d, &mut ads);
    let thr = 1e-12 * dn;
    for k in 0..rows.len() {
        let ad = ads[k];
        if ad <= thr || !live[k] || s[k] >= hits.t2 * ad {
            continue;
        }
        hits.offer(k, s[k] / ad);
    }
    (hits.k1 != usize::MAX && hits.t2 > hits.t1 * (1.0 + RAY_GAP) + 1e-300).then_some(hits.k1)
}

/// The two smallest hitting times of a ray seen so far: `t1` of row `k1`,
/// and the runner-up `t2` (the ray certifies `k1` as a facet when `t2`
/// exceeds `t1` by the relative gap [`RAY_GAP`]).
struct FirstHits {
    t1: f64,
    k1: usize,
    t2: f64,
}

impl FirstHits {
    fn new() -> Self {
        FirstHits { t1: f64::INFINITY, k1: usize::MAX, t2: f64::INFINITY }
    }

    /// Records that row `k` is hit at time `t` (the caller has checked
    /// `t < t2`).
    #[inline]
    fn offer(&mut self, k: usize, t: f64) {
        if t < self.t1 {
            self.t2 = self.t1;
            self.t1 = t;
            self.k1 = k;
        } else {
            self.t2 = t;
        }
    }
}

/// Facet certificates for row `k` without LP: rays from `c` toward points of
/// the hyperplane of row `k`, starting at its foot point `c + s_k a_k` and
/// moving within the hyperplane past each row that blocks the ray (at most
/// `steps` rays). Returns every row a ray hit strictly first.
fn walk(rows: &Rows, s: &[f64], live: &[bool], c: &[f64], k: usize, steps: usize) -> Vec<usize> {
    let ak = rows.row(k);
    let mut z: Vec<f64> = c.iter().zip(ak).map(|(ci, ai)| ci + s[k] * ai).collect();
    let mut out = Vec::new();
    for _ in 0..steps {
        let d: Vec<f64> = z.iter().zip(c).map(|(zi, ci)| zi - ci).collect();
        let Some(j) = shoot(rows, s, live, &d) else { break };
        out.push(j);
        if j == k {
            break;
        }
        // Move z within a_k·x = b_k onto a_j·x = b_j − 0.01 s_j.
        let aj = rows.row(j);
        let g = dot(aj, ak);
        let denom = 1.0 - g * g;
        if denom < 1e-9 {
            break;
        }
        let viol = dot(aj, &z) - rows.b[j] + 0.01 * s[j];
        let f = viol / denom;
        for t in 0..z.len() {
            z[t] -= f * (aj[t] - g * ak[t]);
        }
    }
    out
}

/// Verdict of one Clarkson test.
enum Test {
    /// The facets found so far imply the row.
    Implied,
    /// This point satisfies the facets found so far and violates the row.
    Violated(Vec<f64>),
    /// No reliable answer.
    Unsure,
}

struct Facets {
    rows: Rows,
    /// The last basis, and a cache of (objective, optimal basis) pairs: a
    /// test starts from the basis whose objective is closest to its own.
    last: Option<Vec<usize>>,
    cache: Vec<(Vec<f64>, Vec<usize>)>,
}

impl Facets {
    fn remember(&mut self, d: &[f64], basis: &[usize]) {
        const CACHE: usize = 2048;
        if self.cache.len() < CACHE {
            self.cache.push((d.to_vec(), basis.to_vec()));
        } else {
            let slot = self.rows.len().wrapping_mul(7919).wrapping_add(basis[0]) % CACHE;
            self.cache[slot] = (d.to_vec(), basis.to_vec());
        }
        self.last = Some(basis.to_vec());
    }

    fn push(&mut self, p: &Rows, k: usize) {
        self.rows.push(p.row(k), p.b[k]);
    }

    /// The LP over the facets by constraint generation: solve it over a
    /// small working set `W ⊆ F` (the rows most aligned with `a_k`), add the
    /// rows of `F` its answer violates, repeat. `W ⊆ F`, so "implied by `W`"
    /// already proves "implied by `F`", and a point of `W` that satisfies all
    /// of `F` is a point of `F`. `None` when it does not settle quickly.
    fn test_working_set(&mut self, p: &Rows, k: usize, c: &[f64], tol: Tol) -> Option<Test> {
        let n = p.n;
        let ak = p.row(k);
        let bk = p.b[k];
        let mf = self.rows.len();
        let mut vals = vec![0.0; mf];
        self.rows.mul(ak, &mut vals);
        let mut idx: Vec<usize> = (0..mf).collect();
        let first = (4 * n).min(mf);
        idx.select_nth_unstable_by(first - 1, |&i, &j| vals[j].total_cmp(&vals[i]));
        let mut in_w = vec![false; mf];
        let mut w: Vec<usize> = idx[..first].to_vec();
        for &i in &w {
            in_w[i] = true;
        }
        let stop = bk + 2.0 * tol.abs + 2.0 * ROUNDING * bk.abs();
        for _ in 0..10 {
            let mut sub = Rows::new(n);
            for &i in &w {
                sub.push(self.rows.row(i), self.rows.b[i]);
            }
            // Rows of F to rank for addition: most violated at `x`, or most
            // aligned with the ray `d`.
            let score: Vec<f64> = match simplex::maximize(&sub, ak, c, &[], stop) {
                Outcome::Optimal { value, .. } if tol.le_dist(value, bk) => {
                    return Some(Test::Implied);
                }
                Outcome::Optimal { x, .. } | Outcome::Reached { x, .. } => {
                    let xn = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                    self.rows.mul(&x, &mut vals);
                    let viol: Vec<f64> = (0..mf)
                        .map(|i| {
                            let b = self.rows.b[i];
                            let v = vals[i] - b;
                            if v > 1e-9 * (1.0 + b.abs() + xn) { v } else { f64::NEG_INFINITY }
                        })
                        .collect();
                    if viol.iter().all(|v| *v == f64::NEG_INFINITY) {
                        return Some(Test::Violated(x));
                    }
                    viol
                }
                Outcome::Unbounded { d, .. } => {
                    let dn = dot(&d, &d).sqrt();
                    self.rows.mul(&d, &mut vals);
                    (0..mf)
                        .map(|i| if vals[i] > 1e-9 * dn { vals[i] } else { f64::NEG_INFINITY })
                        .collect()
                }
                Outcome::Failed => return None,
            };
            let mut cand: Vec<usize> =
                (0..mf).filter(|&i| !in_w[i] && score[i] > f64::NEG_INFINITY).collect();
            if cand.is_empty() {
                return None;
            }
            let add = (2 * n).min(cand.len());
            cand.select_nth_unstable_by(add - 1, |&i, &j| score[j].total_cmp(&score[i]));
            for &i in &cand[..add] {
                in_w[i] = true;
                w.push(i);
            }
        }
        None
    }

    fn test(&mut self, p: &Rows, k: usize, c: &[f64], tol: Tol, engine: LpEngine) -> Test {
        let ak = p.row(k);
        let bk = p.b[k];
        if engine == LpEngine::Simplex
            && self.rows.len() > WS_MIN * p.n
            && let Some(t) = self.test_working_set(p, k, c, tol)
        {
            return t;
        }
        if engine == LpEngine::Simplex {
            let near = self
                .cache
                .iter()
                .map(|(d, b)| (dot(d, ak), b))
                .max_by(|x, y| x.0.total_cmp(&y.0))
                .map(|(_, b)| b.as_slice());
            let mut warm: Vec<&[usize]> = Vec::with_capacity(2);
            warm.extend(near);
            warm.extend(self.last.as_deref());
            let stop = bk + 2.0 * tol.abs + 2.0 * ROUNDING * bk.abs();
            match simplex::maximize(&self.rows, ak, c, &warm, stop) {
                Outcome::Optimal { x, basis, value, .. } => {
                    self.remember(ak, &basis);
                    if tol.le_dist(value, bk) {
                        return Test::Implied;
                    }
                    return Test::Violated(x);
                }
                Outcome::Reached { x, basis } => {
                    self.remember(ak, &basis);
                    return Test::Violated(x);
                }
                Outcome::Unbounded { x, d } => {
                    let ad = dot(ak, &d);
                    let dn = dot(&d, &d).sqrt();
                    let ok = ad > 1e-9 * dn
                        && (0..self.rows.len()).all(|r| self.rows.dot_row(r, &d) <= 1e-9 * dn);
                    if ok {
                        let t = ((bk + 1.0 - dot(ak, &x)) / ad).max(0.0);
                        let y: Vec<f64> = x.iter().zip(&d).map(|(xi, di)| xi + t * di).collect();
                        return Test::Violated(y);
                    }
                }
                Outcome::Failed => {}
            }
        }
        // Clarabel over the facets plus a_k x ≤ b_k + 1 (which bounds the LP).
        let n = p.n;
        let mf = self.rows.len();
        let a = Mat::from_fn(mf + 1, n, |i, j| if i < mf { self.rows.row(i)[j] } else { ak[j] });
        let b = Col::from_fn(mf + 1, |i| if i < mf { self.rows.b[i] } else { bk + 1.0 });
        let cc = Col::from_fn(n, |j| -ak[j]);
        let s = LpSolver::with_engine(a.as_ref(), b.as_ref(), None, engine).minimize(cc.as_ref());
        match s.status {
            LpStatus::Optimal if tol.le_dist(-s.value, bk) => Test::Implied,
            LpStatus::Optimal => Test::Violated(s.x.iter().copied().collect()),
            _ => Test::Unsure,
        }
    }
}

/// Clarkson's algorithm from the interior point `c`; returns the kept rows
/// (indices into `p`).
pub(super) fn clarkson(p: &Polytope, c: &[f64], tol: Tol, engine: LpEngine) -> Vec<usize> {
    let (m, n) = (p.nrows(), p.dim());
    let mut run = Clarkson::new(p, c, tol, engine);
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&i, &j| run.s[i].total_cmp(&run.s[j]));

    // Seeding: rays along row normals (closest rows first), ±axes and
    // pseudo-random directions; O(m·n) each, no LP.
    let dirs = run.seed_directions();
    run.shoot_seeds(&dirs);

    // Filter: rows implied by the bounding box of the facets found so far.
    if run.facets.rows.len() >= n && engine == LpEngine::Simplex {
        run.drop_box_implied();
    }

    // Clarkson's loop.
    run.search(&order);
    (0..m).filter(|&k| matches!(run.st[k], St::Facet | St::Kept)).collect()
}

/// Clarkson's algorithm in progress over the rows of one polytope.
struct Clarkson<'a> {
    /// The polytope's rows.
    rows: Rows,
    /// Their slacks `b − A c` at the interior point `c`.
    s: Vec<f64>,
    /// The interior point all rays start from.
    c: &'a [f64],
    tol: Tol,
    engine: LpEngine,
    /// What is known of each row.
    st: Vec<St>,
    /// The rows not known to be redundant (those a ray can hit), set when
    /// Clarkson's loop starts.
    live: Vec<bool>,
    /// The facets found so far: the rows of every LP test.
    facets: Facets,
    /// The generator of the seeded pseudo-random directions.
    rng: ChaCha8Rng,
}

impl<'a> Clarkson<'a> {
    /// The rows of `p` and their slacks at `c`, every row unknown, no facet.
    fn new(p: &Polytope, c: &'a [f64], tol: Tol, engine: LpEngine) -> Self {
        let (m, n) = (p.nrows(), p.dim());
        let mut rows = Rows::new(n);
        for i in 0..m {
            let r: Vec<f64> = (0..n).map(|j| p.a()[(i, j)]).collect();
            rows.push(&r, p.b()[i]);
        }
        let s: Vec<f64> = (0..m).map(|k| p.b()[k] - rows.dot_row(k, c)).collect();
        Clarkson {
            rows,
            s,
            c,
            tol,
            engine,
            st: vec![St::Unknown; m],
            live: Vec::new(),
            facets: Facets { rows: Rows::new(n), last: None, cache: Vec::new() },
            rng: ChaCha8Rng::seed_from_u64(0x5EED_0000 ^ (m as u64) << 8 ^ n as u64),
        }
    }

    /// Row `k` is a facet (or is kept as one) with status `st`: the LP
    /// tests now include it.
    fn add_facet(&mut self, k: usize, st: St) {
        self.st[k] = st;
        self.facets.push(&self.rows, k);
    }

    /// The seeding directions, `n` entries each: the row normals (at most
    /// 4096 of them, evenly strided), the ±axes and `max(4n, 32)` seeded
    /// pseudo-random directions.
    fn seed_directions(&mut self) -> Vec<f64> {
        let (m, n) = (self.rows.len(), self.rows.n);
        let mut dirs: Vec<f64> = Vec::new();
        let stride = m.div_ceil(4096);
        for k in (0..m).step_by(stride) {
            dirs.extend_from_slice(self.rows.row(k));
        }
        for j in 0..n {
            for sgn in [1.0, -1.0] {
                let mut e = vec![0.0; n];
                e[j] = sgn;
                dirs.extend_from_slice(&e);
            }
        }
        for _ in 0..(4 * n).max(32) {
            for _ in 0..n {
                dirs.push(uniform(&mut self.rng));
            }
        }
        dirs
    }

    /// Shoots a ray from `c` along every direction of `dirs`: a row hit
    /// strictly first (by the relative gap [`RAY_GAP`]) is a facet. Batched
    /// `A·D` (faer matmul), then the first and second hit per column.
    fn shoot_seeds(&mut self, dirs: &[f64]) {
        let (m, n) = (self.rows.len(), self.rows.n);
        let s = &self.s;
        let ndirs = dirs.len() / n;
        let amat = Mat::from_fn(m, n, |i, j| self.rows.row(i)[j]);
        let block = 128;
        let mut start = 0;
        while start < ndirs {
            let cols = block.min(ndirs - start);
            let dm = Mat::from_fn(n, cols, |i, j| dirs[(start + j) * n + i]);
            let ad = &amat * &dm;
            for j in 0..cols {
                let mut hits = FirstHits::new();
                let dn = dm.col(j).norm_l2();
                for k in 0..m {
                    let v = ad[(k, j)];
                    // `s_k / v < t2` without dividing for the many rows hit late.
                    if v > 1e-12 * dn && s[k] < hits.t2 * v {
                        hits.offer(k, s[k] / v);
                    }
                }
                let FirstHits { t1, k1, t2 } = hits;
                if k1 != usize::MAX && t2 > t1 * (1.0 + RAY_GAP) && self.st[k1] == St::Unknown {
                    self.st[k1] = St::Facet;
                    self.facets.push(&self.rows, k1);
                }
            }
            start += cols;
        }
    }

    /// The bounding-box filter: marks redundant every unknown row whose
    /// support over the bounding box of the facets found so far (2n
    /// warm-started LPs) is at most its right-hand side.
    fn drop_box_implied(&mut self) {
        let (m, n) = (self.rows.len(), self.rows.n);
        let (c, tol) = (self.c, self.tol);
        let mut lo = vec![f64::NEG_INFINITY; n];
        let mut hi = vec![f64::INFINITY; n];
        let mut warm: Option<Vec<usize>> = None;
        for j in 0..n {
            for sgn in [1.0, -1.0] {
                let mut e = vec![0.0; n];
                e[j] = sgn;
                let w: Vec<&[usize]> = warm.iter().map(|b| b.as_slice()).collect();
                if let Outcome::Optimal { value, basis, .. } =
                    simplex::maximize(&self.facets.rows, &e, c, &w, f64::INFINITY)
                {
                    let v = value + 1e-9 * (1.0 + value.abs());
                    if sgn > 0.0 {
                        hi[j] = v;
                    } else {
                        lo[j] = -v;
                    }
                    warm = Some(basis);
                }
            }
        }
        for k in 0..m {
            if self.st[k] != St::Unknown {
                continue;
            }
            let r = self.rows.row(k);
            let mut h = 0.0;
            for j in 0..n {
                let v = r[j];
                if v > 0.0 {
                    h += v * hi[j];
                } else if v < 0.0 {
                    h += v * lo[j];
                }
            }
            if h.is_finite() && tol.le_dist(h, self.rows.b[k]) {
                self.st[k] = St::Redundant;
            }
        }
    }

    /// Clarkson's loop: decides every row still unknown, in `order`, by
    /// cheap walks while they pay off (at least one walk in five certifies
    /// its own row) and otherwise by LP tests.
    fn search(&mut self, order: &[usize]) {
        self.live = self.st.iter().map(|&x| x != St::Redundant).collect();
        let (mut walks, mut walk_hits) = (0usize, 0usize);
        for &k in order {
            if self.st[k] != St::Unknown {
                continue;
            }
            // Cheap certificates first, while they pay off (at least one walk in
            // five certifies its own row).
            if walks < 32 || 5 * walk_hits >= walks {
                walks += 1;
                if self.walk_certifies(k) {
                    walk_hits += 1;
                    continue;
                }
            }
            self.decide(k);
        }
    }

    /// Walks toward the hyperplane of row `k` ([`walk`], at most 4 rays):
    /// every unknown row a ray hits strictly first is a facet. Whether row
    /// `k` itself was.
    fn walk_certifies(&mut self, k: usize) -> bool {
        let mut hit = false;
        for j in walk(&self.rows, &self.s, &self.live, self.c, k, 4) {
            if self.st[j] == St::Unknown {
                self.add_facet(j, St::Facet);
                if j == k {
                    hit = true;
                }
            }
        }
        hit
    }

    /// Decides row `k` by Clarkson's test: an LP over the facets found so
    /// far; when they do not imply the row, the ray from `c` to the LP's
    /// maximizer certifies a new facet (row `k` or another, then tested
    /// again), retried with perturbed directions up to four times before
    /// the row is kept undecided.
    fn decide(&mut self, k: usize) {
        let c = self.c;
        let mut perturb = 0;
        loop {
            match self.facets.test(&self.rows, k, c, self.tol, self.engine) {
                Test::Implied => {
                    self.st[k] = St::Redundant;
                    self.live[k] = false;
                    break;
                }
                Test::Unsure => {
                    self.add_facet(k, St::Kept);
                    break;
                }
                Test::Violated(x) => {
                    let mut d: Vec<f64> = x.iter().zip(c).map(|(xi, ci)| xi - ci).collect();
                    if perturb > 0 {
                        let dn = dot(&d, &d).sqrt();
                        for v in d.iter_mut() {
                            *v += 1e-3 * dn * uniform(&mut self.rng);
                        }
                    }
                    match shoot(&self.rows, &self.s, &self.live, &d) {
                        Some(j) if j == k => {
                            self.add_facet(k, St::Facet);
                            break;
                        }
                        Some(j) if self.st[j] == St::Unknown => {
                            self.add_facet(j, St::Facet);
                        }
                        _ => {
                            perturb += 1;
                            if perturb > 4 {
                                self.add_facet(k, St::Kept);
                                break;
                            }
                        }
                    }
                }
            }
        }
    }
}
