//! The facet graph of an H-polytope, kept up to date under halfspace
//! insertion.
//!
//! This module owns [`FacetGraph`]: an irredundant representation
//! $\{x : a_i^\top x \le b_i\}$ of a bounded, full-dimensional polytope
//! together with, for every facet $F_i = P \cap \{a_i^\top x = b_i\}$, the
//! list of its neighbours (the rows $j$ for which $F_i \cap F_j$ is a ridge,
//! i.e. the irredundant rows of $F_i$). Inserting halfspaces costs what the
//! insertion changes: only the facets that a new halfspace touches are
//! recomputed, each from its old neighbours and the new rows that touch it.
//! It is the data structure behind the output-sensitive projection of
//! [`crate::ops::shadow`], and through it behind every $\mathrm{Pre}$ of the
//! invariant-set recursions (paper eq. 13).
//!
//! # Algorithm
//! A halfspace $a_r^\top x \le b_r$ that cuts $P$ removes the cap
//! $K_r = P \cap \{a_r^\top x > b_r\}$. The facets of $P$ that meet $K_r$
//! ("touched" facets) form a connected part of the facet graph (the cap's
//! boundary on $\partial P$ is a disc), so they are found by a breadth-first
//! search from the rows active at $\arg\max_P a_r^\top x$, testing each
//! neighbour by its bounding box, an interior point and, when both are
//! inconclusive, one small LP over the facet. Then:
//! - a touched facet $F_q$ becomes $F_q \cap \{\text{new rows touching it}\}$:
//!   its new neighbours are the irredundant rows among its old neighbours and
//!   those new rows (adjacency only shrinks otherwise: $F_q \cap F_j$ can only
//!   lose points), and it dies when nothing of it is left;
//! - a new facet $F_r$'s neighbours are among the facets it touches and the
//!   new rows that touch one of those (two new rows that meet inside $P$ both
//!   reach some common old facet, since $P$ is bounded).
//!
//! Each facet's irredundant rows are computed in an orthonormal frame of its
//! hyperplane by [`Polytope::remove_redundant`]'s Clarkson algorithm, so
//! distances stay distances and the one tolerance keeps its meaning.
//!
//! # Tolerance
//! A row that cuts $P$ by at most `tol.abs` is not inserted; a facet that
//! shrinks to nothing (empty by more than `tol.abs` in its hyperplane) dies.
//! Adjacency is symmetrized by union: when the two sides of an edge
//! disagree by rounding, the edge is kept (a superfluous edge costs a test,
//! a missing one could hide a facet of a projection).

use super::redundancy::{Engine, Interior, Irredundant};
use super::simplex::{self, Outcome, Rows};
use crate::error::{Error, Result};
use crate::lp::{LpSolver, LpStatus};
use crate::polytope::Polytope;
use crate::tol::Tol;
use faer::{Col, Mat, MatRef};

/// One facet's data: its frame, neighbours and what the touch tests need.
#[derive(Debug, Clone)]
struct Facet {
    /// Orthonormal basis $U$ of $a_q^\perp$, `n × (n−1)` row-major.
    frame: Vec<f64>,
    /// Neighbours (row ids), increasing.
    nbr: Vec<u32>,
    /// The neighbours restricted to the frame: $U^\top a_j$, $b_j - b_q a_j^\top a_q$.
    rows: Rows,
    /// A point of the facet's relative interior, in frame coordinates.
    center: Vec<f64>,
    /// Bounding box of the facet in frame coordinates (flat along the
    /// facet's normal, so it bounds nearly parallel caps tightly).
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// Whether `lo`/`hi` are computed (they are filled lazily, by the first
    /// touch test that needs them).
    boxed: bool,
    /// Points of the facet (frame coordinates): the box LPs' maximizers.
    witness: Vec<Vec<f64>>,
    /// For each neighbour, when known, a point of their common ridge with
    /// positive slack in every other row (frame coordinates): while a new
    /// row leaves it strictly inside, the ridge survives without an LP.
    rw: Vec<Option<Vec<f64>>>,
    /// Last optimal basis of a touch LP (indices into `rows`).
    basis: Option<Vec<usize>>,
}

impl Facet {
    /// Keeps the neighbours at positions `keep` (increasing).
    fn keep_neighbors(&mut self, keep: &[usize]) {
        let mut rows = Rows::new(self.rows.n);
        let mut nbr = Vec::with_capacity(keep.len());
        let mut rw = Vec::with_capacity(keep.len());
        for &k in keep {
            rows.push(self.rows.row(k), self.rows.b[k]);
            nbr.push(self.nbr[k]);
            rw.push(self.rw[k].take());
        }
        self.rows = rows;
        self.nbr = nbr;
        self.rw = rw;
        self.basis = None;
    }

    /// Adds neighbour `id` with its restricted row (unit normal `r`, `rhs`).
    fn add_neighbor(&mut self, id: u32, r: &[f64], rhs: f64) {
        let pos = self.nbr.binary_search(&id).unwrap_or_else(|p| p);
        let mut rows = Rows::new(self.rows.n);
        for i in 0..self.rows.len() {
            if i == pos {
                rows.push(r, rhs);
            }
            rows.push(self.rows.row(i), self.rows.b[i]);
        }
        if pos == self.rows.len() {
            rows.push(r, rhs);
        }
        self.nbr.insert(pos, id);
        self.rw.insert(pos, None);
        self.rows = rows;
        self.basis = None;
    }
}

/// What one [`FacetGraph::insert`] did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Insertion {
    /// For every inserted row, in input order: its id when it became a
    /// facet, `None` when it did not cut the set by more than the tolerance
    /// or was made redundant by the other rows of the batch.
    pub ids: Vec<Option<usize>>,
    /// For every inserted row: $\max_{x \in P} a_r^\top x - b_r$ over the set
    /// before the insertion (a distance; positive when the row cuts).
    pub depth: Vec<f64>,
    /// Ids of facets that existed before and are redundant now.
    pub removed: Vec<usize>,
    /// Ids of facets that existed before and whose neighbours changed.
    pub changed: Vec<usize>,
    /// Edges of the facet graph that did not exist before (pairs of ids,
    /// smaller id first), each once.
    pub new_edges: Vec<(usize, usize)>,
}

/// An irredundant bounded polytope with its facet adjacency graph, grown by
/// halfspace insertion (see the module documentation).
///
/// Row ids are stable: a row keeps its id until it becomes redundant, and
/// ids are never reused.
///
/// # Example
/// ```
/// use faer::{col, mat};
/// use polytope::{ops::FacetGraph, Polytope, Tol};
/// let cube = Polytope::from_bounds(col![-1.0, -1.0, -1.0].as_ref(), col![1.0, 1.0, 1.0].as_ref()).unwrap();
/// let mut g = FacetGraph::new(&cube, Tol::DEFAULT).unwrap();
/// assert_eq!(g.len(), 6);
/// // Every face of a cube meets four others.
/// assert!(g.ids().all(|i| g.neighbors(i).len() == 4));
/// // Cutting a corner adds a triangle and makes three facets its neighbours.
/// let ins = g.insert(mat![[1.0, 1.0, 1.0]].as_ref(), col![2.5].as_ref()).unwrap();
/// let corner = ins.ids[0].unwrap();
/// assert_eq!(g.neighbors(corner).len(), 3);
/// ```
#[derive(Debug, Clone)]
pub struct FacetGraph {
    n: usize,
    tol: Tol,
    a: Vec<f64>,
    b: Vec<f64>,
    facets: Vec<Option<Facet>>,
    alive: usize,
    /// A point with positive slack in every row.
    interior: Vec<f64>,
    /// Its smallest slack when it was chosen.
    interior_radius: f64,
    /// Last optimal basis of a cut LP (row ids).
    cut_basis: Option<Vec<usize>>,
    /// Visit stamps of the breadth-first searches.
    stamp: Vec<u32>,
    epoch: u32,
}

/// Largest number of rows inserted together (see [`FacetGraph::insert`]).
const CHUNK: usize = 8;

/// Rows of a set that count as parallel: restricted norm below this.
const PARALLEL: f64 = 1e-9;

impl FacetGraph {
    /// The facet graph of `p` (redundant rows are dropped).
    ///
    /// # Algorithm
    /// The bounding box of `p` is the starting polytope (its graph is known
    /// in closed form); the rows of `p` are then inserted in batches, so that
    /// building costs what each batch changes rather than one redundancy
    /// removal over all rows per facet. Box facets that `p` does not cut away
    /// stay (they coincide with facets of `p` up to the tolerance).
    ///
    /// # Errors
    /// [`Error::Empty`] for an empty `p`, [`Error::Unbounded`] for an
    /// unbounded one, [`Error::Lp`] when an LP fails.
    pub fn new(p: &Polytope, tol: Tol) -> Result<Self> {
        let n = p.dim();
        assert!(n >= 2, "FacetGraph: dimension {n} < 2");
        let bb = p.bounding_box()?;
        let (lo, hi) = (bb.lo(), bb.hi());
        // Inflate the box slightly so that box rows are strictly outside
        // every facet of p that they do not coincide with.
        let span = (0..n).fold(0.0f64, |m, j| m.max(hi[j] - lo[j])).max(1.0);
        let pad = 1e-3 * span;
        let mut g = FacetGraph {
            n,
            tol,
            a: Vec::new(),
            b: Vec::new(),
            facets: Vec::new(),
            alive: 0,
            interior: (0..n).map(|j| 0.5 * (lo[j] + hi[j])).collect(),
            interior_radius: 0.0,
            cut_basis: None,
            stamp: Vec::new(),
            epoch: 0,
        };
        for j in 0..n {
            for s in [1.0, -1.0] {
                let mut r = vec![0.0; n];
                r[j] = s;
                g.a.extend_from_slice(&r);
                g.b.push(if s > 0.0 { hi[j] + pad } else { -lo[j] + pad });
                g.facets.push(None);
            }
        }
        // Facet 2j is x_j ≤ hi, 2j+1 is −x_j ≤ −lo; neighbours: every other
        // axis.
        for id in 0..2 * n {
            let j = id / 2;
            let nbr: Vec<u32> = (0..2 * n).filter(|&k| k / 2 != j).map(|k| k as u32).collect();
            let f = g.facet_of(id, &nbr, None)?.ok_or(Error::Empty)?;
            g.facets[id] = Some(f);
            g.alive += 1;
        }
        // Insert p's rows in batches (deterministic order).
        let m = p.nrows();
        let batch = (8 * n).max(16);
        let mut start = 0;
        while start < m {
            let end = (start + batch).min(m);
            let a = p.a().subrows(start, end - start);
            let b = p.b().subrows(start, end - start);
            g.insert(a, b)?;
            start = end;
        }
        Ok(g)
    }

    /// Dimension of the space.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Number of facets.
    pub fn len(&self) -> usize {
        self.alive
    }

    /// Whether there is no facet (never true for a built graph).
    pub fn is_empty(&self) -> bool {
        self.alive == 0
    }

    /// Ids of the facets, increasing.
    pub fn ids(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.facets.len()).filter(|&i| self.facets[i].is_some())
    }

    /// Whether `id` is a facet now.
    pub fn is_facet(&self, id: usize) -> bool {
        self.facets.get(id).is_some_and(Option::is_some)
    }

    /// Row `id`: unit normal and right-hand side (also for rows that are no
    /// longer facets).
    ///
    /// # Panics
    /// If `id` was never given out.
    pub fn row(&self, id: usize) -> (&[f64], f64) {
        (&self.a[id * self.n..(id + 1) * self.n], self.b[id])
    }

    /// Neighbours of facet `id` (empty for a row that is not a facet).
    pub fn neighbors(&self, id: usize) -> &[u32] {
        match self.facets.get(id) {
            Some(Some(f)) => &f.nbr,
            _ => &[],
        }
    }

    /// A point with positive slack in every row.
    pub fn interior(&self) -> &[f64] {
        &self.interior
    }

    /// The facets as a polytope (rows in increasing id order).
    pub fn polytope(&self) -> Polytope {
        let ids: Vec<usize> = self.ids().collect();
        self.rows_polytope(&ids)
    }

    fn rows_of(&self, ids: &[usize]) -> Rows {
        let mut rows = Rows::new(self.n);
        for &i in ids {
            rows.push(self.row(i).0, self.b[i]);
        }
        rows
    }

    /// Restricts row `c` to the frame of facet `q` (frame `u`): the
    /// restricted normal (not normalized) and right-hand side.
    fn restrict(&self, q: usize, u: &[f64], c: usize) -> (Vec<f64>, f64) {
        let n = self.n;
        let (aq, bq) = self.row(q);
        let (ac, bc) = self.row(c);
        let mut r = vec![0.0; n - 1];
        for i in 0..n {
            let v = ac[i];
            if v != 0.0 {
                for (j, rj) in r.iter_mut().enumerate() {
                    *rj += v * u[i * (n - 1) + j];
                }
            }
        }
        (r, bc - bq * simplex::dot(ac, aq))
    }

    /// The facet of row `q` bounded by the candidate rows `cand`: `None`
    /// when nothing of it is left (the row is redundant). `hint` is a
    /// previous relative-interior point in the same frame.
    fn facet_of(&self, q: usize, cand: &[u32], hint: Option<&Facet>) -> Result<Option<Facet>> {
        let n = self.n;
        let (aq, _) = self.row(q);
        let frame = match hint {
            Some(f) => f.frame.clone(),
            None => householder_frame(aq),
        };
        let mut ra: Vec<f64> = Vec::with_capacity(cand.len() * (n - 1));
        let mut rb: Vec<f64> = Vec::with_capacity(cand.len());
        let mut ids: Vec<u32> = Vec::with_capacity(cand.len());
        for &c in cand {
            let c = c as usize;
            if c == q {
                continue;
            }
            let (r, rhs) = self.restrict(q, &frame, c);
            let norm = simplex::dot(&r, &r).sqrt();
            if norm <= PARALLEL {
                // Parallel to the facet: no constraint within it, or none of
                // it is left.
                if rhs < -self.tol.abs {
                    return Ok(None);
                }
                continue;
            }
            ra.extend(r.iter().map(|v| v / norm));
            rb.push(rhs / norm);
            ids.push(c as u32);
        }
        if ids.is_empty() {
            return Err(Error::Unbounded);
        }
        let m = ids.len();
        let sub = Polytope::from_unit_rows(
            Mat::from_fn(m, n - 1, |i, j| ra[i * (n - 1) + j]),
            Col::from_fn(m, |i| rb[i]),
        );
        let hint = hint.map(|f| Interior { center: f.center.clone(), radius: 0.0 });
        let (kept, interior) =
            match sub.irredundant_rows_from(self.tol, Engine::Simplex, hint.as_ref()) {
                Ok(r) => r,
                Err(Error::Unbounded) => return Err(Error::Unbounded),
                Err(e) => return Err(e),
            };
        let kept = match kept {
            Irredundant::Empty => return Ok(None),
            Irredundant::Rows(r) => r,
        };
        let Some(interior) = interior else { return Ok(None) };
        let mut rows = Rows::new(n - 1);
        let mut nbr = Vec::with_capacity(kept.len());
        for &k in &kept {
            rows.push(&ra[k * (n - 1)..(k + 1) * (n - 1)], rb[k]);
            nbr.push(ids[k]);
        }
        // Neighbours by id order, rows in the same order.
        let mut order: Vec<usize> = (0..nbr.len()).collect();
        order.sort_by_key(|&k| nbr[k]);
        let mut srows = Rows::new(n - 1);
        let mut snbr = Vec::with_capacity(nbr.len());
        for &k in &order {
            srows.push(rows.row(k), rows.b[k]);
            snbr.push(nbr[k]);
        }
        let nk = snbr.len();
        let f = Facet {
            frame,
            nbr: snbr,
            rows: srows,
            rw: vec![None; nk],
            center: interior.center,
            lo: vec![f64::NEG_INFINITY; n - 1],
            hi: vec![f64::INFINITY; n - 1],
            boxed: false,
            witness: Vec::new(),
            basis: None,
        };
        Ok(Some(f))
    }

    /// Facet `q` (data `f`) cut by the new rows `new`: its old neighbours
    /// stay but for those in `at_risk` (whose ridge with `q` a new row
    /// touches), which are tested, as are the new rows, by one LP each over
    /// the facet's other rows. `None` when nothing of the facet is left.
    fn update_facet(
        &self,
        q: usize,
        f: &Facet,
        new: &[u32],
        at_risk: &[u32],
    ) -> Result<Option<Facet>> {
        let n = self.n;
        let mut rows = f.rows.clone();
        let mut ids = f.nbr.clone();
        let mut rw = f.rw.clone();
        for &r in new {
            let (v, rhs) = self.restrict(q, &f.frame, r as usize);
            let norm = simplex::dot(&v, &v).sqrt();
            if norm <= PARALLEL {
                if rhs < -self.tol.abs {
                    return Ok(None);
                }
                continue;
            }
            let vn: Vec<f64> = v.iter().map(|x| x / norm).collect();
            rows.push(&vn, rhs / norm);
            ids.push(r);
            rw.push(None);
        }
        let m = rows.len();
        let old = f.nbr.len();
        let min_slack = |x: &[f64]| {
            (0..m).map(|i| rows.b[i] - rows.dot_row(i, x)).fold(f64::INFINITY, f64::min)
        };
        let thin = 100.0 * self.tol.abs;
        let center = if min_slack(&f.center) > thin {
            f.center.clone()
        } else {
            match simplex::chebyshev_point(&rows) {
                Some(c) if min_slack(&c) > thin => c,
                // Empty, thin or uncertified: the full computation decides.
                _ => {
                    let mut cand = f.nbr.clone();
                    cand.extend_from_slice(new);
                    return self.facet_of(q, &cand, Some(f));
                }
            }
        };
        // Candidates to test: at-risk old neighbours and the new rows.
        let mut test: Vec<usize> = Vec::new();
        for (k, id) in ids.iter().enumerate() {
            if k >= f.nbr.len() || at_risk.binary_search(id).is_ok() {
                test.push(k);
            }
        }
        // Each test relaxes its own row (and a dropped row stays relaxed):
        // the row set, hence every warm basis, stays the same.
        let mut keep = vec![true; m];
        let mut warm: Option<Vec<usize>> = None;
        for &k in &test {
            if k < old
                && let Some(w) = &rw[k]
                && (old..m).all(|j| !keep[j] || rows.b[j] - rows.dot_row(j, w) > thin)
            {
                // The ridge keeps a point strictly inside every new row.
                continue;
            }
            let bk = rows.b[k];
            rows.b[k] = f64::INFINITY;
            let w: Vec<&[usize]> = warm.as_deref().into_iter().collect();
            let stop = bk + 2.0 * self.tol.abs;
            let ak = rows.row(k);
            let on_ridge = |x: &[f64]| -> Option<Vec<f64>> {
                let (ac, ax) = (simplex::dot(ak, &center), simplex::dot(ak, x));
                let t = (bk - ac) / (ax - ac);
                (t > 0.0 && t < 1.0)
                    .then(|| center.iter().zip(x).map(|(c, xi)| c + t * (xi - c)).collect())
            };
            match simplex::maximize(&rows, ak, &center, &w, stop) {
                Outcome::Optimal { value, basis, x, .. } => {
                    warm = Some(basis);
                    if self.tol.le_dist(value, bk) {
                        keep[k] = false;
                    } else {
                        rw[k] = on_ridge(&x);
                    }
                }
                Outcome::Reached { basis, x } => {
                    warm = Some(basis);
                    rw[k] = on_ridge(&x);
                }
                Outcome::Unbounded { .. } => {}
                Outcome::Failed => {
                    // No certified answer: the full computation decides.
                    let mut cand = f.nbr.clone();
                    cand.extend_from_slice(new);
                    return self.facet_of(q, &cand, Some(f));
                }
            }
            if keep[k] {
                rows.b[k] = bk;
            }
        }
        let mut order: Vec<usize> = (0..m).filter(|&i| keep[i]).collect();
        order.sort_by_key(|&i| ids[i]);
        let mut srows = Rows::new(n - 1);
        let mut snbr = Vec::with_capacity(order.len());
        let mut srw = Vec::with_capacity(order.len());
        for &i in &order {
            srows.push(rows.row(i), rows.b[i]);
            snbr.push(ids[i]);
            srw.push(rw[i].take());
        }
        let changed = snbr != f.nbr;
        let mut nf = Facet {
            frame: f.frame.clone(),
            nbr: snbr,
            rows: srows,
            rw: srw,
            center,
            lo: f.lo.clone(),
            hi: f.hi.clone(),
            boxed: f.boxed,
            witness: Vec::new(),
            basis: None,
        };
        if changed {
            // The old box still bounds the (smaller) facet; refresh it lazily.
            nf.boxed = false;
        } else {
            nf.witness = f.witness.clone();
        }
        Ok(Some(nf))
    }

    /// The facet's bounding box in its frame by 2(n−1) warm-started LPs
    /// (left infinite where an LP gives no certified answer).
    fn fill_box(f: &mut Facet, tol: Tol) {
        f.boxed = true;
        f.witness.clear();
        let d_n = f.rows.n;
        let mut warm: Option<Vec<usize>> = None;
        let mut d = vec![0.0; d_n];
        for j in 0..d_n {
            for s in [1.0, -1.0] {
                d.fill(0.0);
                d[j] = s;
                let w: Vec<&[usize]> = warm.as_deref().into_iter().collect();
                if let Outcome::Optimal { value, basis, x, .. } =
                    simplex::maximize(&f.rows, &d, &f.center, &w, f64::INFINITY)
                {
                    f.witness.push(x);
                    let slack = tol.abs + 1e-9 * (1.0 + value.abs());
                    if s > 0.0 {
                        f.hi[j] = value + slack;
                    } else {
                        f.lo[j] = -value - slack;
                    }
                    warm = Some(basis);
                }
            }
        }
    }

    /// Whether the cap $\{a^\top x \ge b - \mathrm{tol}\}$ meets facet `q`.
    fn touches(&mut self, q: usize, a: &[f64], b: f64) -> bool {
        let n = self.n;
        let thr = b - self.tol.abs;
        let (aq, bq) = (self.a[q * n..(q + 1) * n].to_vec(), self.b[q]);
        let Some(f) = self.facets[q].as_mut() else { return false };
        // The frame direction and the constant part a·p_q.
        let mut d = vec![0.0; n - 1];
        let mut c0 = 0.0;
        for i in 0..n {
            c0 += a[i] * bq * aq[i];
            for (j, dj) in d.iter_mut().enumerate() {
                *dj += a[i] * f.frame[i * (n - 1) + j];
            }
        }
        if c0 + simplex::dot(&d, &f.center) >= thr {
            return true;
        }
        if !f.boxed {
            Self::fill_box(f, self.tol);
        }
        let mut ub = c0;
        for j in 0..n - 1 {
            ub += (d[j] * f.lo[j]).max(d[j] * f.hi[j]);
        }
        if ub < thr {
            return false;
        }
        if f.witness.iter().any(|w| c0 + simplex::dot(&d, w) >= thr) {
            return true;
        }
        let warm: Vec<&[usize]> = f.basis.as_deref().into_iter().collect();
        match simplex::maximize(&f.rows, &d, &f.center, &warm, thr - c0) {
            Outcome::Optimal { value, basis, .. } => {
                f.basis = Some(basis);
                c0 + value >= thr
            }
            Outcome::Reached { basis, .. } => {
                f.basis = Some(basis);
                true
            }
            // No certified answer: say touched (the facet is recomputed,
            // which is always correct).
            Outcome::Unbounded { .. } | Outcome::Failed => true,
        }
    }

    /// $\max_{x \in P} a^\top x$ with the rows active at the maximizer:
    /// `(value, active ids)`.
    fn cut_lp(&mut self, rows: &Rows, ids: &[usize], a: &[f64]) -> Result<(f64, Vec<usize>)> {
        let warm: Vec<usize> = match &self.cut_basis {
            Some(bs) => {
                // Map ids to positions in `rows`.
                let pos: Vec<usize> =
                    bs.iter().filter_map(|&id| ids.binary_search(&id).ok()).collect();
                if pos.len() == self.n { pos } else { Vec::new() }
            }
            None => Vec::new(),
        };
        let w: Vec<&[usize]> = if warm.is_empty() { vec![] } else { vec![&warm[..]] };
        match simplex::maximize(rows, a, &self.interior, &w, f64::INFINITY) {
            Outcome::Optimal { value, basis, .. } => {
                let act: Vec<usize> = basis.iter().map(|&k| ids[k]).collect();
                self.cut_basis = Some(act.clone());
                Ok((value, act))
            }
            Outcome::Unbounded { .. } => Err(Error::Unbounded),
            Outcome::Reached { .. } | Outcome::Failed => {
                // The certified LP core with its clarabel fallback.
                let m = ids.len();
                let am = Mat::from_fn(m, self.n, |i, j| rows.row(i)[j]);
                let bm = Col::from_fn(m, |i| rows.b[i]);
                let c = Col::from_fn(self.n, |j| -a[j]);
                let s = LpSolver::new(am.as_ref(), bm.as_ref()).minimize(c.as_ref());
                match s.status {
                    LpStatus::Optimal => {
                        let x: Vec<f64> = (0..self.n).map(|j| s.x[j]).collect();
                        let xn = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                        let act: Vec<usize> = (0..m)
                            .filter(|&i| {
                                rows.dot_row(i, &x)
                                    >= rows.b[i] - 1e-9 * (1.0 + rows.b[i].abs() + xn)
                            })
                            .map(|i| ids[i])
                            .collect();
                        Ok((-s.value, act))
                    }
                    LpStatus::Unbounded => Err(Error::Unbounded),
                    LpStatus::Infeasible => Err(Error::Empty),
                    status => Err(Error::Lp { status }),
                }
            }
        }
    }

    /// Inserts the halfspaces $a_r^\top x \le b_r$ (rows of `a`, any
    /// scaling) and updates the facets and their adjacency.
    ///
    /// # Errors
    /// [`Error::NonFinite`] / [`Error::ZeroRow`] for bad rows,
    /// [`Error::Empty`] when the rows leave nothing of the set (no interior:
    /// decided by a certified LP over the facets and the rows when a chunk
    /// of rows kills every facet), [`Error::Lp`] when an LP fails,
    /// [`Error::Unbounded`] when a facet is left without neighbours (an
    /// uncertified, collapsing step).
    ///
    /// After an error the graph is still the facet graph of a set between
    /// the old one and the intersection: the rows are inserted a few at a
    /// time, and the chunk that failed is undone (the rows before it stay
    /// inserted).
    ///
    /// # Panics
    /// If `a.ncols() != self.dim()` or `b.nrows() != a.nrows()`.
    #[track_caller]
    pub fn insert(&mut self, a: MatRef<'_, f64>, b: faer::ColRef<'_, f64>) -> Result<Insertion> {
        self.insert_deeper(a, b, 0.0)
    }

    /// [`FacetGraph::insert`], inserting only the rows that cut the set by
    /// more than `min_depth` (a distance; the tolerance applies below it).
    /// The set then contains the exact intersection and exceeds it by at
    /// most `min_depth` along the normal of every skipped row.
    ///
    /// # Errors
    /// As [`FacetGraph::insert`].
    ///
    /// # Panics
    /// As [`FacetGraph::insert`].
    #[track_caller]
    pub fn insert_deeper(
        &mut self,
        a: MatRef<'_, f64>,
        b: faer::ColRef<'_, f64>,
        min_depth: f64,
    ) -> Result<Insertion> {
        let n = self.n;
        assert_eq!(a.ncols(), n, "FacetGraph::insert: rows of the wrong dimension");
        assert_eq!(b.nrows(), a.nrows(), "FacetGraph::insert: b has the wrong length");
        let k = a.nrows();
        let mut out = Insertion { ids: vec![None; k], depth: vec![0.0; k], ..Default::default() };
        if k == 0 {
            return Ok(out);
        }
        // Normalized input rows.
        let mut rows_in: Vec<(Vec<f64>, f64)> = Vec::with_capacity(k);
        for i in 0..k {
            let r: Vec<f64> = (0..n).map(|j| a[(i, j)]).collect();
            if !r.iter().all(|v| v.is_finite()) || !b[i].is_finite() {
                return Err(Error::NonFinite { what: "inserted row", row: i, col: 0 });
            }
            let s = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if s == 0.0 {
                return Err(Error::ZeroRow { row: i });
            }
            let scale = simplex::pow2_near(s);
            let r: Vec<f64> = r.iter().map(|v| v / scale).collect();
            let nrm = simplex::dot(&r, &r).sqrt();
            rows_in.push((r.iter().map(|v| v / nrm).collect(), b[i] / scale / nrm));
        }
        // 1. Cut LPs over the current set.
        let old_ids: Vec<usize> = self.ids().collect();
        let rows = self.rows_of(&old_ids);
        let mut cutting: Vec<(usize, Vec<usize>)> = Vec::new(); // (input index, active ids)
        for (i, (r, rb)) in rows_in.iter().enumerate() {
            let (v, act) = self.cut_lp(&rows, &old_ids, r)?;
            out.depth[i] = v - rb;
            if !self.tol.le_dist(v, *rb) && v - rb > min_depth {
                cutting.push((i, act));
            }
        }
        // Parallel duplicates within the batch: keep the tightest.
        cutting.sort_by(|x, y| {
            let (ra, ba) = &rows_in[x.0];
            let (rb_, bb) = &rows_in[y.0];
            for j in 0..n {
                let o = ra[j].total_cmp(&rb_[j]);
                if o != std::cmp::Ordering::Equal && (ra[j] - rb_[j]).abs() > 1e-12 {
                    return o;
                }
            }
            ba.total_cmp(bb)
        });
        cutting.dedup_by(|y, x| {
            let (ra, _) = &rows_in[x.0];
            let (rb_, _) = &rows_in[y.0];
            (0..n).all(|j| (ra[j] - rb_[j]).abs() <= 1e-12)
        });
        cutting.sort_by_key(|c| c.0);
        if min_depth > 0.0 && cutting.len() > 1 {
            // Rows implied within `min_depth` by the set and the other rows of
            // the batch are not inserted either (one LP each, sequentially,
            // so that two rows never excuse each other).
            let mut all = self.rows_of(&old_ids);
            let base = all.len();
            for (i, _) in &cutting {
                all.push(&rows_in[*i].0, rows_in[*i].1);
            }
            let mut keep = vec![true; cutting.len()];
            let mut warm: Option<Vec<usize>> = None;
            for t in 0..cutting.len() {
                let k = base + t;
                let bk = all.b[k];
                all.b[k] = f64::INFINITY;
                let (a_k, _) = &rows_in[cutting[t].0];
                let stop = bk + min_depth;
                let w: Vec<&[usize]> = warm.as_deref().into_iter().collect();
                let implied = match simplex::maximize(&all, a_k, &self.interior, &w, stop) {
                    Outcome::Optimal { value, basis, .. } => {
                        warm = Some(basis);
                        value <= stop
                    }
                    Outcome::Reached { basis, .. } => {
                        warm = Some(basis);
                        false
                    }
                    _ => false,
                };
                if implied {
                    keep[t] = false;
                } else {
                    all.b[k] = bk;
                }
            }
            let mut t = 0;
            cutting.retain(|_| {
                t += 1;
                keep[t - 1]
            });
        }
        if cutting.is_empty() {
            return Ok(out);
        }
        // 2. Insert in a seeded pseudo-random order, a few rows at a time:
        // a row's cap over a set that already holds most of its batch is
        // small (the randomized incremental construction), while a whole
        // batch cut into the old set at once touches every facet its caps
        // cross.
        let mut order: Vec<usize> = (0..cutting.len()).collect();
        let mut state = 0x9E37_79B9_7F4A_7C15u64 ^ (cutting.len() as u64);
        for i in (1..order.len()).rev() {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            order.swap(i, (state % (i as u64 + 1)) as usize);
        }
        let first_new = self.facets.len();
        let mut snapshot: std::collections::BTreeMap<usize, Vec<u32>> = Default::default();
        let mut created: Vec<usize> = Vec::new();
        let mut pos = 0;
        let mut chunk_len = 1usize;
        while pos < order.len() {
            let end = (pos + chunk_len).min(order.len());
            let chunk: Vec<usize> = order[pos..end].to_vec();
            pos = end;
            chunk_len = (chunk_len * 2).min(CHUNK);
            // Re-test against the current set: earlier rows of the batch may
            // have made a row redundant.
            let ids_now: Vec<usize> = self.ids().collect();
            let rows_now = self.rows_of(&ids_now);
            let mut part: Vec<(usize, Vec<usize>)> = Vec::with_capacity(chunk.len());
            for &c in &chunk {
                let i = cutting[c].0;
                let (r, rb) = &rows_in[i];
                let (v, act) = self.cut_lp(&rows_now, &ids_now, r)?;
                if !self.tol.le_dist(v, *rb) && v - rb > min_depth {
                    part.push((i, act));
                }
            }
            if part.is_empty() {
                continue;
            }
            let ids = self.insert_chunk(&rows_in, &part, &mut snapshot)?;
            for (t, id) in ids.into_iter().enumerate() {
                if let Some(id) = id {
                    out.ids[part[t].0] = Some(id);
                    created.push(id);
                }
            }
        }
        // 3. Report against the state before the call.
        for slot in out.ids.iter_mut() {
            if slot.is_some_and(|id| !self.is_facet(id)) {
                *slot = None;
            }
        }
        let mut edges: Vec<(usize, usize)> = Vec::new();
        for (&q, old) in &snapshot {
            if q >= first_new {
                continue;
            }
            match &self.facets[q] {
                None => out.removed.push(q),
                Some(f) => {
                    if f.nbr != *old {
                        out.changed.push(q);
                    }
                    for &p in &f.nbr {
                        if old.binary_search(&p).is_err() {
                            let p = p as usize;
                            edges.push((p.min(q), p.max(q)));
                        }
                    }
                }
            }
        }
        for &r in &created {
            if let Some(f) = &self.facets[r] {
                for &p in &f.nbr {
                    let p = p as usize;
                    edges.push((p.min(r), p.max(r)));
                }
            }
        }
        edges.sort_unstable();
        edges.dedup();
        out.new_edges = edges;
        out.removed.sort_unstable();
        out.changed.sort_unstable();
        Ok(out)
    }

    /// Rows `ids` as a polytope (in that order).
    fn rows_polytope(&self, ids: &[usize]) -> Polytope {
        let n = self.n;
        let a = Mat::from_fn(ids.len(), n, |i, j| self.a[ids[i] * n + j]);
        let b = Col::from_fn(ids.len(), |i| self.b[ids[i]]);
        Polytope::from_unit_rows(a, b)
    }

    /// Undoes a chunk that failed before its neighbour lists were touched:
    /// puts the `taken` facets back, forgets the rows from `first_new` on
    /// and restores the count; returns `e`.
    fn roll_back(
        &mut self,
        first_new: usize,
        taken: Vec<(usize, Facet)>,
        alive: usize,
        e: Error,
    ) -> Error {
        for (q, f) in taken {
            self.facets[q] = Some(f);
        }
        self.facets.truncate(first_new);
        self.a.truncate(first_new * self.n);
        self.b.truncate(first_new);
        self.stamp.truncate(first_new);
        self.alive = alive;
        self.cut_basis = None;
        e
    }

    /// Inserts the rows `part` (input index into `rows_in`, ids active at
    /// their maximizer over the current set), all of which cut the set.
    /// Records in `snapshot` the neighbour list of every existing facet
    /// before its first change; returns the ids of the rows that became
    /// facets.
    fn insert_chunk(
        &mut self,
        rows_in: &[(Vec<f64>, f64)],
        cutting: &[(usize, Vec<usize>)],
        snapshot: &mut std::collections::BTreeMap<usize, Vec<u32>>,
    ) -> Result<Vec<Option<usize>>> {
        let n = self.n;
        let mut result: Vec<Option<usize>> = vec![None; cutting.len()];
        // New ids (not facets yet).
        let first_new = self.facets.len();
        let mut new_ids = Vec::with_capacity(cutting.len());
        for (i, _) in cutting {
            let (r, rb) = &rows_in[*i];
            self.a.extend_from_slice(r);
            self.b.push(*rb);
            self.facets.push(None);
            new_ids.push(self.facets.len() - 1);
        }
        self.stamp.resize(self.facets.len(), 0);
        // 2. Touched facets of each new row, by breadth-first search.
        let mut touched_by: Vec<Vec<usize>> = Vec::with_capacity(cutting.len());
        let mut touching: std::collections::BTreeMap<usize, Vec<u32>> = Default::default();
        for (t, (_, seeds)) in cutting.iter().enumerate() {
            let r = new_ids[t];
            let (ar, br) = (self.a[r * n..(r + 1) * n].to_vec(), self.b[r]);
            self.epoch = self.epoch.wrapping_add(1);
            if self.epoch == 0 {
                self.stamp.iter_mut().for_each(|s| *s = 0);
                self.epoch = 1;
            }
            let ep = self.epoch;
            let mut queue: Vec<usize> = Vec::new();
            let mut found: Vec<usize> = Vec::new();
            for &s in seeds {
                if self.stamp[s] != ep {
                    self.stamp[s] = ep;
                    queue.push(s);
                }
            }
            while let Some(q) = queue.pop() {
                // Seeds are active at the maximizer: touched without a test.
                if !(seeds.contains(&q) || self.touches(q, &ar, br)) {
                    continue;
                }
                found.push(q);
                let nb: Vec<u32> = self.neighbors(q).to_vec();
                for p in nb {
                    let p = p as usize;
                    if self.stamp[p] != ep && self.is_facet(p) {
                        self.stamp[p] = ep;
                        queue.push(p);
                    }
                }
            }
            found.sort_unstable();
            for &q in &found {
                touching.entry(q).or_default().push(r as u32);
            }
            touched_by.push(found);
        }
        // 3. Touched old facets: recompute from old neighbours and the new
        // rows touching them.
        // Until step 5 only `self.facets` of touched and new ids, `alive`
        // and the rows are changed, so that a failure can be undone.
        let alive_before = self.alive;
        let mut taken: Vec<(usize, Facet)> = Vec::with_capacity(touching.len());
        let mut old_nbr: std::collections::BTreeMap<usize, Vec<u32>> = Default::default();
        let mut died: Vec<usize> = Vec::new();
        for (&q, rs) in &touching {
            taken.push((q, self.facets[q].take().expect("touched facets are facets")));
            let f = &taken.last().expect("just pushed").1;
            // Old neighbours whose ridge with q a new row may cut: those the
            // new rows touching q also touch. The others keep their ridge.
            let at_risk: Vec<u32> = f
                .nbr
                .iter()
                .copied()
                .filter(|&p| {
                    rs.iter().any(|&r| {
                        let t = (r as usize) - first_new;
                        touched_by[t].binary_search(&(p as usize)).is_ok()
                    })
                })
                .collect();
            let nf = match self.update_facet(q, f, rs, &at_risk) {
                Ok(nf) => nf,
                Err(e) => return Err(self.roll_back(first_new, taken, alive_before, e)),
            };
            old_nbr.insert(q, f.nbr.clone());
            match nf {
                Some(nf) => self.facets[q] = Some(nf),
                None => {
                    died.push(q);
                    self.alive -= 1;
                }
            }
        }
        // 4. New facets. Within the hyperplane of a new row, the rows of the
        // facets it touches bound the old set, dead ones included (without
        // them, a row made redundant by the others of its chunk could bound
        // a piece of its hyperplane outside the old set and pass for a
        // facet); a dead row does not meet the new set, so it is no
        // neighbour of a facet that is left.
        for (t, found) in touched_by.iter().enumerate() {
            let r = new_ids[t];
            let mut cand: Vec<u32> = Vec::new();
            for &q in found {
                cand.push(q as u32);
                if let Some(rs) = touching.get(&q) {
                    cand.extend(rs.iter().copied().filter(|&x| x as usize != r));
                }
            }
            cand.sort_unstable();
            cand.dedup();
            match self.facet_of(r, &cand, None) {
                Ok(Some(f)) => {
                    self.facets[r] = Some(f);
                    self.alive += 1;
                }
                Ok(None) => {}
                Err(e) => return Err(self.roll_back(first_new, taken, alive_before, e)),
            }
        }
        if self.alive == 0 {
            // Every facet died and no new one was born: the rows emptied the
            // set, which a certified LP over the old facets and the new rows
            // confirms (an interior point there is a failure of the graph).
            let mut ids: Vec<usize> = taken.iter().map(|(q, _)| *q).collect();
            ids.extend_from_slice(&new_ids);
            let e = match self.rows_polytope(&ids).chebyshev_lp() {
                Ok(c) if c.is_empty(self.tol) || c.radius <= self.tol.abs => Error::Empty,
                Ok(_) => Error::Lp { status: LpStatus::NumericalFailure },
                Err(e) => e,
            };
            return Err(self.roll_back(first_new, taken, alive_before, e));
        }
        // 5. Drop dead ids from neighbour lists and symmetrize by union.
        let mut affected: Vec<usize> = touching.keys().copied().collect();
        affected.extend_from_slice(&new_ids);
        affected.retain(|&q| self.facets[q].is_some());
        for &q in &died {
            if let Some(nb) = old_nbr.get(&q) {
                affected.extend(nb.iter().map(|&p| p as usize).filter(|&p| self.is_facet(p)));
            }
        }
        affected.sort_unstable();
        affected.dedup();
        let mut add: Vec<(usize, usize)> = Vec::new();
        for &q in &affected {
            let Some(f) = self.facets[q].as_ref() else { continue };
            let live: Vec<usize> =
                (0..f.nbr.len()).filter(|&k| self.is_facet(f.nbr[k] as usize)).collect();
            for &k in &live {
                add.push((f.nbr[k] as usize, q));
            }
            if live.len() != f.nbr.len() {
                old_nbr.entry(q).or_insert_with(|| f.nbr.clone());
                let f = self.facets[q].as_mut().expect("checked");
                f.keep_neighbors(&live);
            }
        }
        for (p, q) in add {
            // q lists p; make p list q.
            let Some(f) = self.facets[p].as_ref() else { continue };
            if f.nbr.binary_search(&(q as u32)).is_ok() {
                continue;
            }
            let (r, rhs) = self.restrict(p, &f.frame, q);
            let norm = simplex::dot(&r, &r).sqrt();
            if norm <= PARALLEL {
                continue;
            }
            old_nbr.entry(p).or_insert_with(|| f.nbr.clone());
            let rn: Vec<f64> = r.iter().map(|v| v / norm).collect();
            let f = self.facets[p].as_mut().expect("checked");
            f.add_neighbor(q as u32, &rn, rhs / norm);
        }
        // 6. Report: first-seen neighbour lists of existing facets, ids.
        for (q, old) in old_nbr {
            snapshot.entry(q).or_insert(old);
        }
        for &q in &died {
            snapshot.entry(q).or_default();
        }
        for (t, _) in cutting.iter().enumerate() {
            let r = new_ids[t];
            if self.facets[r].is_some() {
                result[t] = Some(r);
            }
        }
        debug_assert!(new_ids.iter().all(|&r| r >= first_new));
        self.refresh_interior()?;
        Ok(result)
    }

    /// A Chebyshev centre of the current facets (the simplex from a trivially
    /// feasible start), kept when the LP gives no certified answer and the
    /// old point is still interior.
    fn refresh_interior(&mut self) -> Result<()> {
        let ids: Vec<usize> = self.ids().collect();
        let rows = self.rows_of(&ids);
        let n = self.n;
        let slack = |x: &[f64]| {
            (0..rows.len()).map(|i| rows.b[i] - rows.dot_row(i, x)).fold(f64::INFINITY, f64::min)
        };
        // Keep the point while it stays well inside (a quarter of the depth
        // it had when it was computed): the cut LPs only need a strictly
        // feasible start.
        let now = slack(&self.interior);
        if now > 0.25 * self.interior_radius && now > 0.0 {
            return Ok(());
        }
        if let Some(c) = simplex::chebyshev_point(&rows) {
            let r = slack(&c);
            if r > 0.0 {
                self.interior = c;
                self.interior_radius = r;
                self.cut_basis = None;
                return Ok(());
            }
        }
        if now > 0.0 {
            self.interior_radius = now;
            return Ok(());
        }
        let p = self.polytope();
        let c = p.chebyshev_lp()?;
        if c.is_empty(self.tol) || c.radius <= 0.0 {
            return Err(Error::Empty);
        }
        self.interior = c.center;
        self.interior_radius = c.radius;
        debug_assert_eq!(self.interior.len(), n);
        self.cut_basis = None;
        Ok(())
    }
}

/// An orthonormal basis of $a^\perp$ for a unit vector `a`: the columns but
/// one of the Householder reflection mapping `a` to a coordinate axis,
/// `n × (n−1)` row-major.
fn householder_frame(a: &[f64]) -> Vec<f64> {
    let n = a.len();
    let k = (0..n).max_by(|&i, &j| a[i].abs().total_cmp(&a[j].abs())).unwrap_or(0);
    let s = if a[k] >= 0.0 { 1.0 } else { -1.0 };
    let mut v = a.to_vec();
    v[k] += s;
    let vv = simplex::dot(&v, &v);
    let mut u = vec![0.0; n * (n - 1)];
    for i in 0..n {
        let mut col = 0;
        for j in 0..n {
            if j == k {
                continue;
            }
            let h = if i == j { 1.0 } else { 0.0 } - 2.0 * v[i] * v[j] / vv;
            u[i * (n - 1) + col] = h;
            col += 1;
        }
    }
    u
}

#[allow(dead_code)]
fn _assert_send_sync() {
    fn f<T: Send + Sync>() {}
    f::<FacetGraph>();
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Vertices of `p` by brute force (every n-subset of rows), each with
    /// the rows active at it.
    fn vertices(p: &Polytope) -> Vec<(Vec<f64>, Vec<usize>)> {
        let (m, n) = (p.nrows(), p.dim());
        let mut out: Vec<(Vec<f64>, Vec<usize>)> = Vec::new();
        let mut idx: Vec<usize> = (0..n).collect();
        loop {
            let mm = Mat::from_fn(n, n, |i, j| p.a()[(idx[i], j)]);
            if let Ok(inv) = crate::polytope::invert(mm.as_ref()) {
                let bb = Col::from_fn(n, |i| p.b()[idx[i]]);
                let x = &inv * &bb;
                if p.max_violation(x.as_ref()) <= 1e-9 {
                    let xv: Vec<f64> = (0..n).map(|j| x[j]).collect();
                    if !out
                        .iter()
                        .any(|(v, _)| v.iter().zip(&xv).all(|(a, b)| (a - b).abs() < 1e-7))
                    {
                        let act: Vec<usize> = (0..m)
                            .filter(|&i| {
                                let ax: f64 = (0..n).map(|j| p.a()[(i, j)] * xv[j]).sum();
                                ax >= p.b()[i] - 1e-8
                            })
                            .collect();
                        out.push((xv, act));
                    }
                }
            }
            // next combination
            let mut i = n;
            loop {
                if i == 0 {
                    return out;
                }
                i -= 1;
                if idx[i] < m - n + i {
                    idx[i] += 1;
                    for j in i + 1..n {
                        idx[j] = idx[j - 1] + 1;
                    }
                    break;
                }
            }
        }
    }

    /// Rank of a set of points (affine dimension).
    fn affine_dim(pts: &[&Vec<f64>]) -> usize {
        if pts.len() <= 1 {
            return 0;
        }
        let n = pts[0].len();
        let m = pts.len() - 1;
        let d = Mat::from_fn(m, n, |i, j| pts[i + 1][j] - pts[0][j]);
        let s = d.singular_values().unwrap();
        s.iter().filter(|&&v| v > 1e-7).count()
    }

    /// Adjacency by brute force: facets i, j meet in an (n−2)-face.
    fn brute_adjacency(p: &Polytope) -> Vec<(usize, usize)> {
        let n = p.dim();
        let vs = vertices(p);
        let mut out = Vec::new();
        for i in 0..p.nrows() {
            for j in i + 1..p.nrows() {
                let pts: Vec<&Vec<f64>> = vs
                    .iter()
                    .filter(|(_, a)| a.contains(&i) && a.contains(&j))
                    .map(|(v, _)| v)
                    .collect();
                if pts.len() >= n - 1 && affine_dim(&pts) == n - 2 {
                    out.push((i, j));
                }
            }
        }
        out
    }

    fn random_polytope(n: usize, k: usize, seed: u64) -> Polytope {
        let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        let mut u = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let a = Mat::from_fn(k, n, |_, _| u());
        let b = Col::from_fn(k, |_| 1.0 + 0.5 * u().abs());
        let lo = Col::from_fn(n, |_| -2.0);
        let hi = Col::from_fn(n, |_| 2.0);
        Polytope::new(a, b)
            .unwrap()
            .intersection(&Polytope::from_bounds(lo.as_ref(), hi.as_ref()).unwrap())
            .remove_redundant(Tol::DEFAULT)
            .unwrap()
    }

    fn cube(r: f64) -> Polytope {
        let lo = Col::from_fn(3, |_| -r);
        let hi = Col::from_fn(3, |_| r);
        Polytope::from_bounds(lo.as_ref(), hi.as_ref()).unwrap()
    }

    /// Whether `p ∩ {a x ≤ b}` is empty, by the certified LP of
    /// [`Polytope::is_empty`] (independent of the graph).
    fn lp_empty(p: &Polytope, a: &Mat<f64>, b: &Col<f64>) -> bool {
        p.intersection(&Polytope::new(a.clone(), b.clone()).unwrap())
            .is_empty(Tol::DEFAULT)
            .unwrap()
    }

    /// A row that cuts the whole set away: `Empty`, and the graph is left as
    /// it was (same facets, same adjacency, still usable).
    #[test]
    fn a_row_that_empties_the_set_is_empty() {
        let p = cube(1.0);
        let mut g = FacetGraph::new(&p, Tol::DEFAULT).unwrap();
        let before = g.polytope();
        let edges: Vec<Vec<u32>> = g.ids().map(|i| g.neighbors(i).to_vec()).collect();
        // x1 ≥ 2.
        let (a, b) =
            (Mat::from_fn(1, 3, |_, j| if j == 0 { -1.0 } else { 0.0 }), Col::from_fn(1, |_| -2.0));
        assert!(lp_empty(&p, &a, &b));
        assert!(matches!(g.insert(a.as_ref(), b.as_ref()), Err(Error::Empty)));
        assert_eq!(g.polytope(), before);
        assert_eq!(g.ids().map(|i| g.neighbors(i).to_vec()).collect::<Vec<_>>(), edges);
        // Still usable: a row that cuts gives a facet.
        let (a, b) =
            (Mat::from_fn(1, 3, |_, j| if j == 0 { -1.0 } else { 0.0 }), Col::from_fn(1, |_| -0.5));
        let ins = g.insert(a.as_ref(), b.as_ref()).unwrap();
        assert!(ins.ids[0].is_some());
        assert_eq!(g.len(), 6);
        // And a row at the far side of the new set empties it too.
        let (a, b) =
            (Mat::from_fn(1, 3, |_, j| if j == 0 { 1.0 } else { 0.0 }), Col::from_fn(1, |_| 0.25));
        assert!(matches!(g.insert(a.as_ref(), b.as_ref()), Err(Error::Empty)));
    }

    /// Rows that empty the set only together, inserted as one batch (in
    /// every order, and in batches that split them): `Empty`; when one row
    /// of the batch is left out the set is not empty and the graph is the
    /// exact intersection.
    #[test]
    fn a_batch_that_empties_the_set_is_empty() {
        let p = cube(1.0);
        // x_i ≥ 0.5 (i = 1..3), x1 + x2 + x3 ≤ 1.
        let rows: Vec<([f64; 3], f64)> = vec![
            ([-1.0, 0.0, 0.0], -0.5),
            ([0.0, -1.0, 0.0], -0.5),
            ([0.0, 0.0, -1.0], -0.5),
            ([1.0, 1.0, 1.0], 1.0),
        ];
        let perms: Vec<[usize; 4]> =
            vec![[0, 1, 2, 3], [3, 2, 1, 0], [3, 0, 1, 2], [1, 3, 0, 2], [2, 0, 3, 1]];
        for perm in &perms {
            let a = Mat::from_fn(4, 3, |i, j| rows[perm[i]].0[j]);
            let b = Col::from_fn(4, |i| rows[perm[i]].1);
            assert!(lp_empty(&p, &a, &b));
            let mut g = FacetGraph::new(&p, Tol::DEFAULT).unwrap();
            assert!(matches!(g.insert(a.as_ref(), b.as_ref()), Err(Error::Empty)), "{perm:?}");
            // Split into two batches: the second one empties the set.
            for split in 1..4 {
                let mut g = FacetGraph::new(&p, Tol::DEFAULT).unwrap();
                let (a1, b1) = (a.subrows(0, split), b.subrows(0, split));
                g.insert(a1, b1).unwrap();
                let kept = g.polytope();
                let (a2, b2) = (a.subrows(split, 4 - split), b.subrows(split, 4 - split));
                assert!(matches!(g.insert(a2, b2), Err(Error::Empty)), "{perm:?} {split}");
                // Left usable, holding a set between the first batch's
                // intersection and it cut by rows of the second.
                assert!(g.polytope().is_subset_of(&kept, Tol::DEFAULT).unwrap());
                assert!(!g.polytope().is_empty(Tol::DEFAULT).unwrap());
            }
            // Without any one row, not empty: the graph is the intersection.
            for skip in 0..4 {
                let keep: Vec<usize> = (0..4).filter(|&i| i != skip).collect();
                let a = Mat::from_fn(3, 3, |i, j| rows[perm[keep[i]]].0[j]);
                let b = Col::from_fn(3, |i| rows[perm[keep[i]]].1);
                assert!(!lp_empty(&p, &a, &b));
                let mut g = FacetGraph::new(&p, Tol::DEFAULT).unwrap();
                g.insert(a.as_ref(), b.as_ref()).unwrap();
                let exact = p
                    .intersection(&Polytope::new(a, b).unwrap())
                    .remove_redundant(Tol::DEFAULT)
                    .unwrap();
                assert!(g.polytope().approx_eq(&exact, Tol::DEFAULT.scaled(10.0)).unwrap());
                assert_eq!(g.len(), exact.nrows());
            }
        }
    }

    /// Random batches against the LP: a batch empties the set exactly when
    /// the LP says so (with a margin either way), and otherwise the graph is
    /// the intersection.
    #[test]
    fn emptiness_agrees_with_the_lp() {
        for seed in 0..40u64 {
            let n = 3 + (seed % 2) as usize;
            let p = random_polytope(n, 10, seed + 300);
            let extra = random_polytope(n, 12, seed + 400);
            // Shift the extra rows in so that the batch empties the set about
            // half of the time.
            let shift = if seed % 2 == 0 { -1.1 } else { -0.6 };
            let a = Mat::from_fn(extra.nrows(), n, |i, j| extra.a()[(i, j)]);
            let b = Col::from_fn(extra.nrows(), |i| extra.b()[i] + shift);
            let q = p.intersection(&Polytope::new(a.clone(), b.clone()).unwrap());
            let c = q.chebyshev_lp().unwrap();
            if c.radius.abs() < 1e-4 {
                continue; // too close to call either way
            }
            let mut g = FacetGraph::new(&p, Tol::DEFAULT).unwrap();
            match g.insert(a.as_ref(), b.as_ref()) {
                Err(Error::Empty) => assert!(c.radius < 0.0, "seed {seed}: not empty by the LP"),
                Ok(_) => {
                    assert!(c.radius > 0.0, "seed {seed}: empty by the LP");
                    let exact = q.remove_redundant(Tol::DEFAULT).unwrap();
                    assert!(g.polytope().approx_eq(&exact, Tol::DEFAULT.scaled(10.0)).unwrap());
                }
                Err(e) => panic!("seed {seed}: {e}"),
            }
        }
    }

    /// The graph equals the brute-force adjacency of random polytopes, and
    /// stays equal to it after insertions.
    #[test]
    fn adjacency_matches_brute_force() {
        for (n, k, seed) in [(3, 12, 1), (3, 25, 2), (4, 14, 3), (4, 20, 4), (3, 40, 5)] {
            let p = random_polytope(n, k, seed);
            let g = FacetGraph::new(&p, Tol::DEFAULT).unwrap();
            let q = g.polytope();
            assert!(q.approx_eq(&p, Tol::DEFAULT.scaled(10.0)).unwrap(), "n={n} k={k}");
            let ids: Vec<usize> = g.ids().collect();
            let mut edges: Vec<(usize, usize)> = Vec::new();
            for (a, &i) in ids.iter().enumerate() {
                for &j in g.neighbors(i) {
                    let b = ids.binary_search(&(j as usize)).unwrap();
                    if a < b {
                        edges.push((a, b));
                    }
                }
            }
            edges.sort_unstable();
            assert_eq!(edges, brute_adjacency(&q), "n={n} k={k} seed={seed}");
            // Symmetric.
            for &i in &ids {
                for &j in g.neighbors(i) {
                    assert!(g.neighbors(j as usize).contains(&(i as u32)));
                }
            }
        }
        // Insertions keep it exact.
        for (n, seed) in [(3usize, 11u64), (4, 12), (3, 13)] {
            let p = random_polytope(n, 10, seed);
            let mut g = FacetGraph::new(&p, Tol::DEFAULT).unwrap();
            let extra = random_polytope(n, 30, seed + 100);
            let mut all = p.clone();
            for chunk in 0..3 {
                let rows: Vec<usize> = (0..extra.nrows()).filter(|i| i % 3 == chunk).collect();
                let a = Mat::from_fn(rows.len(), n, |i, j| extra.a()[(rows[i], j)] * 0.8);
                let b = Col::from_fn(rows.len(), |i| extra.b()[rows[i]] * 0.8);
                let ins = g.insert(a.as_ref(), b.as_ref()).unwrap();
                assert_eq!(ins.ids.len(), rows.len());
                all = all
                    .intersection(&Polytope::new(a, b).unwrap())
                    .remove_redundant(Tol::DEFAULT)
                    .unwrap();
                let q = g.polytope();
                assert!(q.approx_eq(&all, Tol::DEFAULT.scaled(10.0)).unwrap());
                assert_eq!(q.nrows(), all.nrows());
                let ids: Vec<usize> = g.ids().collect();
                let mut edges: Vec<(usize, usize)> = Vec::new();
                for (a, &i) in ids.iter().enumerate() {
                    for &j in g.neighbors(i) {
                        let b = ids.binary_search(&(j as usize)).unwrap();
                        if a < b {
                            edges.push((a, b));
                        }
                    }
                }
                edges.sort_unstable();
                assert_eq!(edges, brute_adjacency(&q), "n={n} seed={seed} chunk={chunk}");
            }
        }
    }
}
