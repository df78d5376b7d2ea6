//! Insertion of halfspaces into a [`FacetGraph`] (see the parent module's
//! algorithm): the cut LPs, the chunks of a batch, the breadth-first search
//! of the touched facets, their update, the new facets, and the undoing of
//! a chunk that fails.

use super::{CHUNK, Facet, FacetGraph, Insertion, PARALLEL};
use crate::error::{Error, Result};
use crate::kernel::dot;
use crate::lp::{LpSolver, LpStatus};
use crate::ops::simplex::{self, Outcome, Rows};
use faer::{Col, Mat, MatRef};
use std::collections::BTreeMap;

impl FacetGraph {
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
        let rows_in = normalized_rows(a, b)?;
        // 1. Cut LPs over the current set.
        let old_ids: Vec<usize> = self.ids().collect();
        let mut cutting = self.cutting_rows(&rows_in, &old_ids, min_depth, &mut out.depth)?;
        keep_tightest_parallel(&mut cutting, &rows_in, n);
        if min_depth > 0.0 && cutting.len() > 1 {
            self.drop_implied_within(&mut cutting, &rows_in, &old_ids, min_depth);
        }
        if cutting.is_empty() {
            return Ok(out);
        }
        // 2. Insert in a seeded pseudo-random order, a few rows at a time:
        // a row's cap over a set that already holds most of its batch is
        // small (the randomized incremental construction), while a whole
        // batch cut into the old set at once touches every facet its caps
        // cross.
        let order = insertion_order(cutting.len());
        let first_new = self.facets.len();
        let mut snapshot: BTreeMap<usize, Vec<u32>> = Default::default();
        let created = self.insert_in_chunks(
            &rows_in,
            &cutting,
            &order,
            min_depth,
            &mut out.ids,
            &mut snapshot,
        )?;
        // 3. Report against the state before the call.
        self.report_insertion(&mut out, &snapshot, &created, first_new);
        Ok(out)
    }

    /// The cut LP of the input row `(r, rb)` over the rows `ids` of the set
    /// (`rows`): the row's depth $\max_{x \in P} r^\top x - b_r$, and the ids
    /// active at the maximizer when the row cuts the set by more than the
    /// tolerance and more than `min_depth`.
    fn cut(
        &mut self,
        rows: &Rows,
        ids: &[usize],
        (r, rb): &(Vec<f64>, f64),
        min_depth: f64,
    ) -> Result<(f64, Option<Vec<usize>>)> {
        let (v, act) = self.cut_lp(rows, ids, r)?;
        let depth = v - rb;
        let cuts = !self.tol.le_dist(v, *rb) && depth > min_depth;
        Ok((depth, cuts.then_some(act)))
    }

    /// Step 1 of an insertion: the cut LP of every input row over the set
    /// of facets `ids`, each row's depth written to `depth`. Returns the
    /// rows that cut (input index, ids active at the maximizer).
    fn cutting_rows(
        &mut self,
        rows_in: &[(Vec<f64>, f64)],
        ids: &[usize],
        min_depth: f64,
        depth: &mut [f64],
    ) -> Result<Vec<(usize, Vec<usize>)>> {
        let rows = self.rows_of(ids);
        let mut cutting: Vec<(usize, Vec<usize>)> = Vec::new(); // (input index, active ids)
        for (i, row) in rows_in.iter().enumerate() {
            let (d, act) = self.cut(&rows, ids, row, min_depth)?;
            depth[i] = d;
            if let Some(act) = act {
                cutting.push((i, act));
            }
        }
        Ok(cutting)
    }

    /// Drops the cutting rows implied within `min_depth` by the set (facets
    /// `old_ids`) and the other cutting rows of the batch: one LP each,
    /// sequentially, so that two rows never excuse each other.
    fn drop_implied_within(
        &self,
        cutting: &mut Vec<(usize, Vec<usize>)>,
        rows_in: &[(Vec<f64>, f64)],
        old_ids: &[usize],
        min_depth: f64,
    ) {
        let mut all = self.rows_of(old_ids);
        let base = all.len();
        for (i, _) in cutting.iter() {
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

    /// Step 2 of an insertion: inserts the cutting rows in `order`, in
    /// chunks of 1, 2, 4, … up to [`CHUNK`] rows, each row re-tested
    /// against the current set first. Writes to `ids` (by input index) the
    /// ids of the rows that became facets and records in `snapshot` the
    /// first-seen neighbour lists; returns the ids created.
    fn insert_in_chunks(
        &mut self,
        rows_in: &[(Vec<f64>, f64)],
        cutting: &[(usize, Vec<usize>)],
        order: &[usize],
        min_depth: f64,
        ids: &mut [Option<usize>],
        snapshot: &mut BTreeMap<usize, Vec<u32>>,
    ) -> Result<Vec<usize>> {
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
                if let (_, Some(act)) = self.cut(&rows_now, &ids_now, &rows_in[i], min_depth)? {
                    part.push((i, act));
                }
            }
            if part.is_empty() {
                continue;
            }
            let new = self.insert_chunk(rows_in, &part, snapshot)?;
            for (t, id) in new.into_iter().enumerate() {
                if let Some(id) = id {
                    ids[part[t].0] = Some(id);
                    created.push(id);
                }
            }
        }
        Ok(created)
    }

    /// Step 3 of an insertion: the report against the state before the
    /// call, from the first-seen neighbour lists `snapshot` and the ids
    /// `created` (ids from `first_new` on are new): drops the ids that are
    /// no longer facets and fills the removed and changed facets and the
    /// new edges.
    fn report_insertion(
        &self,
        out: &mut Insertion,
        snapshot: &BTreeMap<usize, Vec<u32>>,
        created: &[usize],
        first_new: usize,
    ) {
        for slot in out.ids.iter_mut() {
            if slot.is_some_and(|id| !self.is_facet(id)) {
                *slot = None;
            }
        }
        let mut edges: Vec<(usize, usize)> = Vec::new();
        for (&q, old) in snapshot {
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
        for &r in created {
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
    }

    /// Whether the interior point of facet `f` of row `r` is beyond one of
    /// the rows `ids` (strictly).
    fn beyond(&self, r: usize, f: &Facet, ids: &[u32]) -> bool {
        let n = self.n;
        let (ar, br) = self.row(r);
        // x = b_r a_r + U c.
        let x: Vec<f64> = (0..n)
            .map(|i| {
                let u = &f.frame[i * (n - 1)..(i + 1) * (n - 1)];
                br * ar[i] + dot(u, &f.center)
            })
            .collect();
        ids.iter().any(|&q| {
            let (aq, bq) = self.row(q as usize);
            dot(aq, &x) > bq
        })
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
        snapshot: &mut BTreeMap<usize, Vec<u32>>,
    ) -> Result<Vec<Option<usize>>> {
        let mut result: Vec<Option<usize>> = vec![None; cutting.len()];
        // 1. New ids (not facets yet).
        let first_new = self.facets.len();
        let new_ids = self.push_rows(rows_in, cutting);
        // 2. Touched facets of each new row, by breadth-first search.
        let mut touched_by: Vec<Vec<usize>> = Vec::with_capacity(cutting.len());
        let mut touching: BTreeMap<usize, Vec<u32>> = Default::default();
        for (t, (_, seeds)) in cutting.iter().enumerate() {
            let r = new_ids[t];
            let found = self.touched_facets(r, seeds);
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
        let mut old_nbr: BTreeMap<usize, Vec<u32>> = Default::default();
        let mut died: Vec<usize> = Vec::new();
        if let Err(e) = self.update_touched(
            &touching,
            &touched_by,
            first_new,
            &mut taken,
            &mut old_nbr,
            &mut died,
        ) {
            return Err(self.roll_back(first_new, taken, alive_before, e));
        }
        // 4. New facets, from the facets each new row touches that are left
        // and the new rows that touch one of those (see `new_facet`).
        for (t, found) in touched_by.iter().enumerate() {
            let r = new_ids[t];
            match self.new_facet(r, found, &touching) {
                Ok(Some(f)) => {
                    self.facets[r] = Some(f);
                    self.alive += 1;
                }
                Ok(None) => {}
                Err(e) => return Err(self.roll_back(first_new, taken, alive_before, e)),
            }
        }
        if self.alive == 0 {
            let e = self.emptied(&taken, &new_ids);
            return Err(self.roll_back(first_new, taken, alive_before, e));
        }
        // 5. Drop dead ids from neighbour lists and symmetrize by union.
        let affected = self.affected(&touching, &new_ids, &died, &old_nbr);
        self.prune_and_symmetrize(&affected, &mut old_nbr);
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

    /// Step 1 of a chunk: appends the rows of `cutting` (input indices into
    /// `rows_in`) as new ids, not facets yet; returns those ids.
    fn push_rows(
        &mut self,
        rows_in: &[(Vec<f64>, f64)],
        cutting: &[(usize, Vec<usize>)],
    ) -> Vec<usize> {
        let mut new_ids = Vec::with_capacity(cutting.len());
        for (i, _) in cutting {
            let (r, rb) = &rows_in[*i];
            self.a.extend_from_slice(r);
            self.b.push(*rb);
            self.facets.push(None);
            new_ids.push(self.facets.len() - 1);
        }
        self.stamp.resize(self.facets.len(), 0);
        new_ids
    }

    /// Step 2 of a chunk: the facets that new row `r` touches (increasing),
    /// by a breadth-first search of the facet graph from `seeds`, the rows
    /// active at its maximizer (touched without a test).
    fn touched_facets(&mut self, r: usize, seeds: &[usize]) -> Vec<usize> {
        let n = self.n;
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
        found
    }

    /// Step 3 of a chunk: every touched facet `q` cut by the new rows
    /// `touching[q]` (its old neighbours at risk being those that one of
    /// these rows also touches, by `touched_by`). Moves the old facets to
    /// `taken` (for [`FacetGraph::roll_back`]), their neighbour lists to
    /// `old_nbr`, and the facets left empty to `died`.
    fn update_touched(
        &mut self,
        touching: &BTreeMap<usize, Vec<u32>>,
        touched_by: &[Vec<usize>],
        first_new: usize,
        taken: &mut Vec<(usize, Facet)>,
        old_nbr: &mut BTreeMap<usize, Vec<u32>>,
        died: &mut Vec<usize>,
    ) -> Result<()> {
        for (&q, rs) in touching {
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
            let nf = self.update_facet(q, f, rs, &at_risk)?;
            old_nbr.insert(q, f.nbr.clone());
            match nf {
                Some(nf) => self.facets[q] = Some(nf),
                None => {
                    died.push(q);
                    self.alive -= 1;
                }
            }
        }
        Ok(())
    }

    /// Step 4 of a chunk: the facet of new row `r` (`None` when the row is
    /// redundant), bounded by the facets it touches (`found`) that are left
    /// and the new rows (`touching`) that touch one of those.
    ///
    /// Within the row's hyperplane the old set is bounded by the rows of
    /// all the facets it touches, dead ones included: without them a row
    /// made redundant by the others of its chunk can bound a piece of its
    /// hyperplane outside the old set and pass for a facet (and a row that
    /// empties the set has no candidate at all). So when the facet found
    /// has its interior point beyond a dead row, or none was found for want
    /// of rows, it is computed again with the dead rows (which, not meeting
    /// the new set, are no neighbours of a facet that is left).
    fn new_facet(
        &self,
        r: usize,
        found: &[usize],
        touching: &BTreeMap<usize, Vec<u32>>,
    ) -> Result<Option<Facet>> {
        let mut cand: Vec<u32> = Vec::new();
        let mut dead: Vec<u32> = Vec::new();
        for &q in found {
            if self.facets[q].is_some() {
                cand.push(q as u32);
            } else {
                dead.push(q as u32);
            }
            if let Some(rs) = touching.get(&q) {
                cand.extend(rs.iter().copied().filter(|&x| x as usize != r));
            }
        }
        cand.sort_unstable();
        cand.dedup();
        let first = match self.facet_of(r, &cand, None) {
            Ok(Some(f)) if !dead.is_empty() && self.beyond(r, &f, &dead) => None,
            Err(_) if !dead.is_empty() => None,
            other => Some(other),
        };
        first.unwrap_or_else(|| {
            cand.extend_from_slice(&dead);
            cand.sort_unstable();
            self.facet_of(r, &cand, None)
        })
    }

    /// The error of a chunk after which every facet died and no new one was
    /// born: the rows emptied the set ([`Error::Empty`]) when a certified LP
    /// over the old facets `taken` and the new rows `new_ids` confirms it
    /// (an interior point there is a failure of the graph).
    fn emptied(&self, taken: &[(usize, Facet)], new_ids: &[usize]) -> Error {
        let mut ids: Vec<usize> = taken.iter().map(|(q, _)| *q).collect();
        ids.extend_from_slice(new_ids);
        match self.rows_polytope(&ids).chebyshev_lp() {
            Ok(c) if c.is_empty(self.tol) || c.radius <= self.tol.abs => Error::Empty,
            Ok(_) => Error::Lp { status: LpStatus::NumericalFailure },
            Err(e) => e,
        }
    }

    /// The facets whose neighbour lists step 5 of a chunk revisits: the
    /// touched facets and the new rows that are facets, and the live old
    /// neighbours (by `old_nbr`) of the facets that `died`; increasing.
    fn affected(
        &self,
        touching: &BTreeMap<usize, Vec<u32>>,
        new_ids: &[usize],
        died: &[usize],
        old_nbr: &BTreeMap<usize, Vec<u32>>,
    ) -> Vec<usize> {
        let mut affected: Vec<usize> = touching.keys().copied().collect();
        affected.extend_from_slice(new_ids);
        affected.retain(|&q| self.facets[q].is_some());
        for &q in died {
            if let Some(nb) = old_nbr.get(&q) {
                affected.extend(nb.iter().map(|&p| p as usize).filter(|&p| self.is_facet(p)));
            }
        }
        affected.sort_unstable();
        affected.dedup();
        affected
    }

    /// Step 5 of a chunk: drops the dead ids from the neighbour lists of the
    /// `affected` facets and symmetrizes adjacency by union (a facet listed
    /// by `q` lists `q`), recording in `old_nbr` the first-seen list of
    /// every facet it changes.
    fn prune_and_symmetrize(
        &mut self,
        affected: &[usize],
        old_nbr: &mut BTreeMap<usize, Vec<u32>>,
    ) {
        let mut add: Vec<(usize, usize)> = Vec::new();
        for &q in affected {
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
            let norm = dot(&r, &r).sqrt();
            if norm <= PARALLEL {
                continue;
            }
            old_nbr.entry(p).or_insert_with(|| f.nbr.clone());
            let rn: Vec<f64> = r.iter().map(|v| v / norm).collect();
            let f = self.facets[p].as_mut().expect("checked");
            f.add_neighbor(q as u32, &rn, rhs / norm);
        }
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

/// The input rows $a_r^\top x \le b_r$ of an insertion, each scaled by a
/// power of two near its largest entry and then to a unit normal:
/// `(normal, right-hand side)`.
///
/// # Errors
/// [`Error::NonFinite`] / [`Error::ZeroRow`] for the first bad row.
fn normalized_rows(a: MatRef<'_, f64>, b: faer::ColRef<'_, f64>) -> Result<Vec<(Vec<f64>, f64)>> {
    let (k, n) = (a.nrows(), a.ncols());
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
        let nrm = dot(&r, &r).sqrt();
        rows_in.push((r.iter().map(|v| v / nrm).collect(), b[i] / scale / nrm));
    }
    Ok(rows_in)
}

/// Parallel duplicates within the batch of cutting rows (unit normals equal
/// within `1e-12` in every entry): keeps the tightest of each group; the
/// rows stay in input order.
fn keep_tightest_parallel(
    cutting: &mut Vec<(usize, Vec<usize>)>,
    rows_in: &[(Vec<f64>, f64)],
    n: usize,
) {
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
}

/// The order in which `len` cutting rows are inserted: a Fisher–Yates
/// shuffle by a ChaCha8 stream seeded by `len` (deterministic).
fn insertion_order(len: usize) -> Vec<usize> {
    use rand::{Rng, SeedableRng};
    let mut order: Vec<usize> = (0..len).collect();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0x9E37_79B9_7F4A_7C15u64 ^ (len as u64));
    for i in (1..order.len()).rev() {
        order.swap(i, (rng.next_u64() % (i as u64 + 1)) as usize);
    }
    order
}
