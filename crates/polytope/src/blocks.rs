//! Coordinate blocks: partitions of the coordinates $\{0, \dots, n-1\}$ of
//! a set, and what a linear map does to them.
//!
//! This module owns [`Partition`], a deterministic union–find over
//! coordinates whose canonical form is a labelling (one label per
//! coordinate, labels numbered by first appearance), and [`image_blocks`],
//! the blocks of a linear image $M V$ given those of $V$. They serve
//! [`crate::Support::coordinate_blocks`]: a set $V \subseteq \mathbb R^n$
//! is the Cartesian product of its projections onto the groups of a
//! partition, $V = \prod_k \pi_{I_k} V$, whenever each group is a block.
//!
//! # Exactness
//! Only structural zeros count: an entry couples two coordinates unless it
//! is exactly `0.0` (`-0.0` included). No tolerance is applied, so a map
//! with an entry of $10^{-300}$ couples; a partition reported here is
//! exact, never approximate.

/// A partition of $\{0, \dots, n-1\}$ built by merging pairs.
///
/// Deterministic: the result depends on the set of merges only, not their
/// order, and [`Partition::labels`] is canonical.
///
/// # Example
/// ```
/// use polytope::blocks::Partition;
/// let mut p = Partition::singletons(4);
/// p.union(3, 1);
/// assert_eq!(p.labels(), vec![0, 1, 2, 1]);
/// assert_eq!(p.groups(), vec![vec![0], vec![1, 3], vec![2]]);
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Partition {
    parent: Vec<usize>,
}

impl Partition {
    /// Every coordinate in a group of its own.
    pub fn singletons(n: usize) -> Self {
        Partition { parent: (0..n).collect() }
    }

    /// One group of all `n` coordinates.
    pub fn whole(n: usize) -> Self {
        Partition { parent: vec![0; n] }
    }

    /// The partition whose groups are the coordinates of equal label.
    pub fn from_labels(labels: &[usize]) -> Self {
        let mut p = Partition::singletons(labels.len());
        p.join_labels(labels);
        p
    }

    /// Number of coordinates.
    pub fn len(&self) -> usize {
        self.parent.len()
    }

    /// Whether there are no coordinates.
    pub fn is_empty(&self) -> bool {
        self.parent.is_empty()
    }

    /// The representative of `i`'s group (its smallest coordinate).
    ///
    /// # Panics
    /// If `i >= self.len()`.
    #[track_caller]
    pub fn find(&self, mut i: usize) -> usize {
        while self.parent[i] != i {
            i = self.parent[i];
        }
        i
    }

    /// Merges the groups of `i` and `j`.
    ///
    /// # Panics
    /// If `i` or `j` is out of range.
    #[track_caller]
    pub fn union(&mut self, i: usize, j: usize) {
        let (a, b) = (self.find(i), self.find(j));
        // The smaller representative stays: the result does not depend on
        // the order of the merges.
        let (lo, hi) = if a < b { (a, b) } else { (b, a) };
        self.parent[hi] = lo;
    }

    /// Merges every group of `items` into one.
    ///
    /// # Panics
    /// If an item is out of range.
    #[track_caller]
    pub fn union_all(&mut self, items: impl IntoIterator<Item = usize>) {
        let mut first = None;
        for i in items {
            match first {
                None => first = Some(i),
                Some(f) => self.union(f, i),
            }
        }
    }

    /// Merges the coordinates of equal label (the join with the partition
    /// of `labels`).
    ///
    /// # Panics
    /// If `labels.len() != self.len()`.
    #[track_caller]
    pub fn join_labels(&mut self, labels: &[usize]) {
        assert_eq!(labels.len(), self.len(), "join_labels: one label per coordinate");
        let mut first: Vec<(usize, usize)> = Vec::new();
        for (i, &l) in labels.iter().enumerate() {
            match first.iter().find(|(lab, _)| *lab == l) {
                Some(&(_, f)) => self.union(f, i),
                None => first.push((l, i)),
            }
        }
    }

    /// The canonical labelling: coordinate `i` gets the index of its group,
    /// groups numbered by their smallest coordinate.
    pub fn labels(&self) -> Vec<usize> {
        let mut roots: Vec<usize> = Vec::new();
        (0..self.len())
            .map(|i| {
                let r = self.find(i);
                match roots.iter().position(|&x| x == r) {
                    Some(k) => k,
                    None => {
                        roots.push(r);
                        roots.len() - 1
                    }
                }
            })
            .collect()
    }

    /// The groups, each in increasing order, ordered by their smallest
    /// coordinate.
    pub fn groups(&self) -> Vec<Vec<usize>> {
        let labels = self.labels();
        let count = labels.iter().copied().max().map_or(0, |m| m + 1);
        let mut out = vec![Vec::new(); count];
        for (i, &l) in labels.iter().enumerate() {
            out[l].push(i);
        }
        out
    }

    /// Number of groups.
    pub fn count(&self) -> usize {
        (0..self.len()).filter(|&i| self.parent[i] == i).count()
    }
}

/// The blocks of the image $M V$ ($M$ an `m × n` matrix) of a set $V$ with
/// blocks `inner` (`None`: $V$ is one block), as a canonical labelling of
/// the `m` output coordinates.
///
/// Output coordinates $i$ and $i'$ share a block when their rows of $M$
/// touch (have a non-zero entry in) a common block of $V$, directly or
/// through a chain of such rows; a zero row is a block of its own (that
/// coordinate is constantly 0). With $V = \prod_b V_b$ and the groups $R_c$
/// of rows and $B_c$ of blocks of one component, $(Mv)_{R_c} = M_{R_c,
/// B_c} v_{B_c}$, and the $v_{B_c}$ vary independently, so $MV = \prod_c
/// M_{R_c, B_c} \prod_{b \in B_c} V_b$ exactly.
///
/// # Panics
/// If `inner` is given and its length is not `m.ncols()`.
#[track_caller]
pub fn image_blocks(m: faer::MatRef<'_, f64>, inner: Option<&[usize]>) -> Vec<usize> {
    let (rows, cols) = (m.nrows(), m.ncols());
    if let Some(l) = inner {
        assert_eq!(l.len(), cols, "image_blocks: one inner label per column");
    }
    let block_of = |j: usize| inner.map_or(0, |l| l[j]);
    let nblocks = inner.map_or(1, |l| l.iter().copied().max().map_or(0, |x| x + 1));
    // Nodes: the output rows, then the inner blocks.
    let mut p = Partition::singletons(rows + nblocks);
    for i in 0..rows {
        for j in 0..cols {
            if m[(i, j)] != 0.0 {
                p.union(i, rows + block_of(j));
            }
        }
    }
    let labels = p.labels();
    Partition::from_labels(&labels[..rows]).labels()
}

#[cfg(test)]
mod tests;
