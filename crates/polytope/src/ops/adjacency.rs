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

use super::redundancy::{Interior, Irredundant};
use super::simplex::{self, Outcome, Rows};
use crate::error::{Error, Result};
use crate::kernel::dot;
use crate::lp::LpEngine;
use crate::polytope::Polytope;
use crate::tol::Tol;
use faer::{Col, Mat};

mod insert;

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

/// Per neighbour of a facet, a point of their common ridge when one is
/// known (the `rw` of a [`Facet`]).
type RidgePoints = Vec<Option<Vec<f64>>>;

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

    /// Rows `ids` as a polytope (in that order).
    fn rows_polytope(&self, ids: &[usize]) -> Polytope {
        let n = self.n;
        let a = Mat::from_fn(ids.len(), n, |i, j| self.a[ids[i] * n + j]);
        let b = Col::from_fn(ids.len(), |i| self.b[ids[i]]);
        Polytope::from_unit_rows(a, b)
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
        (r, bc - bq * dot(ac, aq))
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
            let norm = dot(&r, &r).sqrt();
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
            match sub.irredundant_rows_from(self.tol, LpEngine::Simplex, hint.as_ref()) {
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
        let Some((mut rows, ids, mut rw)) = self.cut_rows(q, f, new) else { return Ok(None) };
        let thin = 100.0 * self.tol.abs;
        let Some(center) = inner_point(f, &rows, thin) else {
            // Empty, thin or uncertified: the full computation decides.
            return self.recompute_facet(q, f, new);
        };
        // Candidates to test: at-risk old neighbours and the new rows.
        let mut test: Vec<usize> = Vec::new();
        for (k, id) in ids.iter().enumerate() {
            if k >= f.nbr.len() || at_risk.binary_search(id).is_ok() {
                test.push(k);
            }
        }
        let old = f.nbr.len();
        let Some(keep) = self.test_ridges(&mut rows, &mut rw, &center, &test, old, thin) else {
            // No certified answer: the full computation decides.
            return self.recompute_facet(q, f, new);
        };
        Ok(Some(self.updated_facet(f, &rows, &ids, rw, &keep, center)))
    }

    /// The rows of facet `q` (data `f`: its neighbours' rows, ids and ridge
    /// points) followed by the new rows `new` restricted to its frame (unit
    /// normals; a row parallel to the facet is skipped). `None` when a
    /// parallel new row leaves nothing of the facet.
    fn cut_rows(&self, q: usize, f: &Facet, new: &[u32]) -> Option<(Rows, Vec<u32>, RidgePoints)> {
        let mut rows = f.rows.clone();
        let mut ids = f.nbr.clone();
        let mut rw = f.rw.clone();
        for &r in new {
            let (v, rhs) = self.restrict(q, &f.frame, r as usize);
            let norm = dot(&v, &v).sqrt();
            if norm <= PARALLEL {
                if rhs < -self.tol.abs {
                    return None;
                }
                continue;
            }
            let vn: Vec<f64> = v.iter().map(|x| x / norm).collect();
            rows.push(&vn, rhs / norm);
            ids.push(r);
            rw.push(None);
        }
        Some((rows, ids, rw))
    }

    /// Facet `q` (data `f`) computed in full from its old neighbours and the
    /// new rows `new`: the fallback of [`FacetGraph::update_facet`] when a
    /// cheap step gives no certified answer.
    fn recompute_facet(&self, q: usize, f: &Facet, new: &[u32]) -> Result<Option<Facet>> {
        let mut cand = f.nbr.clone();
        cand.extend_from_slice(new);
        self.facet_of(q, &cand, Some(f))
    }

    /// Tests the rows `test` of a cut facet (`rows`, the first `old` of them
    /// its old neighbours; relative-interior point `center`) by one LP each
    /// over the other rows, the tested row relaxed (and a dropped row stays
    /// relaxed, so the row set, hence every warm basis, stays the same).
    /// Records ridge points in `rw`; returns which rows are kept, `None` when
    /// an LP gives no certified answer.
    fn test_ridges(
        &self,
        rows: &mut Rows,
        rw: &mut [Option<Vec<f64>>],
        center: &[f64],
        test: &[usize],
        old: usize,
        thin: f64,
    ) -> Option<Vec<bool>> {
        let m = rows.len();
        let mut keep = vec![true; m];
        let mut warm: Option<Vec<usize>> = None;
        for &k in test {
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
                let (ac, ax) = (dot(ak, center), dot(ak, x));
                let t = (bk - ac) / (ax - ac);
                (t > 0.0 && t < 1.0)
                    .then(|| center.iter().zip(x).map(|(c, xi)| c + t * (xi - c)).collect())
            };
            match simplex::maximize(rows, ak, center, &w, stop) {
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
                Outcome::Failed => return None,
            }
            if keep[k] {
                rows.b[k] = bk;
            }
        }
        Some(keep)
    }

    /// The facet `f` after its update: the `keep` rows of `rows` (ids `ids`,
    /// ridge points `rw`) in neighbour-id order, relative-interior point
    /// `center`, `f`'s frame and box (refreshed lazily when the neighbours
    /// changed) and its witnesses (kept when they did not).
    fn updated_facet(
        &self,
        f: &Facet,
        rows: &Rows,
        ids: &[u32],
        mut rw: RidgePoints,
        keep: &[bool],
        center: Vec<f64>,
    ) -> Facet {
        let (n, m) = (self.n, rows.len());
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
        nf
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
        if c0 + dot(&d, &f.center) >= thr {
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
        if f.witness.iter().any(|w| c0 + dot(&d, w) >= thr) {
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
}

/// A point of a cut facet (rows `rows`, frame coordinates) with slack
/// above `thin` in every row: the facet's old relative-interior point while
/// it has that slack, else the simplex's Chebyshev point; `None` when
/// neither has it (the facet is empty, thin or the LP uncertified).
fn inner_point(f: &Facet, rows: &Rows, thin: f64) -> Option<Vec<f64>> {
    let m = rows.len();
    let min_slack =
        |x: &[f64]| (0..m).map(|i| rows.b[i] - rows.dot_row(i, x)).fold(f64::INFINITY, f64::min);
    if min_slack(&f.center) > thin {
        Some(f.center.clone())
    } else {
        match simplex::chebyshev_point(rows) {
            Some(c) if min_slack(&c) > thin => Some(c),
            _ => None,
        }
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
    let vv = dot(&v, &v);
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
mod tests;
