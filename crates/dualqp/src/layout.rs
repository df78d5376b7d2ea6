//! The constraint rows of a [`crate::Problem`] in least-distance
//! coordinates, $M = G U^{-\top}$ with unit rows, and the row operator the
//! iteration uses: one row, a row times a vector, and the rounding factor of
//! that product.
//!
//! Two layouts hold $M$ ([`Rows`]):
//! - **dense**: the $r \times n$ matrix itself ([`crate::Problem::new`]);
//! - **staged**: a stage basis and one short normal per row
//!   ([`crate::Problem::staged`], [`StagedRows`]). Row $i$ of $G$ is
//!   $a_i^\top B_{s(i)}$, with $B_s$ ($n_s \times n$) the basis of block $s$
//!   and $a_i \in \mathbb R^{n_s}$, so $M_i = \bar a_i^\top \tilde B_{s(i)}$
//!   with $\tilde B_s = B_s U^{-\top}$ and $\bar a_i = a_i / \|a_i^\top
//!   \tilde B_{s(i)}\|$. Only the $\tilde B_s$ (each $n_s \times \ell_s$, its
//!   support $\ell_s$ found from the data) and the normals are stored: for a
//!   condensed MPC problem with $N + 1$ stages of $n_z$ states and inputs,
//!   $O(N^2 n_z n_u)$ numbers in all against $O(r\,n)$ for $M$ and $O(r^2)$
//!   for its Gram matrix. $M_i u$ costs $n_s \ell_s$ multiply-adds once per
//!   block, then $n_s$ per row.

use crate::linalg::dot;

/// Constraint rows given as factors: a stacked stage basis and, per row, a
/// block and a normal. Row $i$ of $G$ is `normal(i)ᵀ · B[block(i)]`, where
/// `B[s]` is the block of `block_sizes[s]` consecutive rows of `basis`
/// (blocks in order) and `normal(i)` has `block_sizes[block(i)]` entries,
/// the normals of all rows stored one after another in `normals`.
///
/// A block may stack any rows over the variables: the states of one
/// prediction stage, the states and inputs of a stage (rate or output rows),
/// or extra decision variables. A block whose rows only involve the first
/// $\ell$ variables keeps that support in the solver's coordinates, which
/// makes every product with it $\ell/n$ as long.
///
/// # Example
/// ```
/// use dualqp::StagedRows;
/// use faer::mat;
/// // Two blocks over x ∈ ℝ³: B₀ = [x₁], B₁ = [x₁ + x₂; x₃]; rows
/// // x₁ ≤ ·, −x₁ ≤ ·, 2(x₁ + x₂) − x₃ ≤ ·.
/// let basis = mat![[1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
/// let rows = StagedRows::new(basis.as_ref(), &[1, 2], &[0, 0, 1], &[1.0, -1.0, 2.0, -1.0]);
/// assert_eq!(rows.nrows(), 3);
/// ```
#[derive(Debug, Clone, Copy)]
pub struct StagedRows<'a> {
    pub(crate) basis: faer::MatRef<'a, f64>,
    pub(crate) block_sizes: &'a [usize],
    pub(crate) row_block: &'a [usize],
    pub(crate) normals: &'a [f64],
}

impl<'a> StagedRows<'a> {
    /// The rows `normal(i)ᵀ · B[row_block[i]]`.
    ///
    /// # Panics
    /// If the block sizes do not add up to the rows of `basis`, a row names
    /// a block out of range, or `normals` does not hold exactly one normal
    /// of its block's size per row.
    #[track_caller]
    pub fn new(
        basis: faer::MatRef<'a, f64>,
        block_sizes: &'a [usize],
        row_block: &'a [usize],
        normals: &'a [f64],
    ) -> Self {
        assert_eq!(
            block_sizes.iter().sum::<usize>(),
            basis.nrows(),
            "the block sizes must add up to the rows of the basis"
        );
        let mut need = 0usize;
        for &b in row_block {
            assert!(b < block_sizes.len(), "a row names block {b}, out of range");
            need += block_sizes[b];
        }
        assert_eq!(normals.len(), need, "normals must hold one normal of its block's size per row");
        StagedRows { basis, block_sizes, row_block, normals }
    }

    /// The number of rows.
    pub fn nrows(&self) -> usize {
        self.row_block.len()
    }

    /// The number of variables.
    pub fn nvars(&self) -> usize {
        self.basis.ncols()
    }
}

/// One block of the staged layout: $\tilde B_s$ at `start` in the basis
/// array, `nb × len` row-major, and its product with a vector at `y` in the
/// stacked products.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Block {
    pub(crate) start: usize,
    pub(crate) nb: usize,
    pub(crate) len: usize,
    pub(crate) y: usize,
}

/// The staged layout (see the module docs).
#[derive(Debug, Clone)]
pub(crate) struct Staged {
    pub(crate) blocks: Vec<Block>,
    /// $\tilde B_s$, block after block.
    pub(crate) basis: Vec<f64>,
    pub(crate) row_block: Vec<u32>,
    /// Offset of each row's normal in `normals`.
    pub(crate) normal_at: Vec<usize>,
    /// $\bar a_i$ (zero for vanishing rows).
    pub(crate) normals: Vec<f64>,
    /// $\sum_s n_s$, the length of the stacked products.
    pub(crate) ny: usize,
}

impl Staged {
    /// The blocks for `sizes` with the supports `lens`.
    pub(crate) fn blocks(sizes: &[usize], lens: &[usize]) -> Vec<Block> {
        let (mut start, mut y) = (0, 0);
        sizes
            .iter()
            .zip(lens)
            .map(|(&nb, &len)| {
                let b = Block { start, nb, len, y };
                start += nb * len;
                y += nb;
                b
            })
            .collect()
    }

    /// The offsets of the normals of rows in blocks `row_block`.
    pub(crate) fn normal_offsets(blocks: &[Block], row_block: &[u32]) -> Vec<usize> {
        let mut at = 0;
        row_block
            .iter()
            .map(|&b| {
                let o = at;
                at += blocks[b as usize].nb;
                o
            })
            .collect()
    }

    /// $y = \tilde B_s v$ into `y` (`nb` entries), row by row in a fixed order.
    #[inline]
    pub(crate) fn apply_block(&self, s: usize, v: &[f64], y: &mut [f64]) {
        let b = self.blocks[s];
        for k in 0..b.nb {
            let row = &self.basis[b.start + k * b.len..b.start + (k + 1) * b.len];
            y[k] = dot(row, &v[..b.len]);
        }
    }

    /// Writes $M_i = \sum_k \bar a_{ik} (\tilde B_s)_k$ into `out[..len]`
    /// (one contiguous update per normal entry, in order) and returns `len`.
    pub(crate) fn row_into(&self, i: usize, out: &mut [f64]) -> usize {
        let b = self.blocks[self.row_block[i] as usize];
        let a = &self.normals[self.normal_at[i]..self.normal_at[i] + b.nb];
        let out = &mut out[..b.len];
        out.iter_mut().for_each(|v| *v = 0.0);
        for k in 0..b.nb {
            let row = &self.basis[b.start + k * b.len..b.start + (k + 1) * b.len];
            crate::linalg::axpy(out, a[k], row);
        }
        b.len
    }

    /// $\bar a_i^\top y_{s(i)}$ for the stacked products `y` (terms added in
    /// the order of the normal's entries).
    #[inline]
    pub(crate) fn normal_dot(&self, i: usize, y: &[f64]) -> f64 {
        let b = self.blocks[self.row_block[i] as usize];
        let a = &self.normals[self.normal_at[i]..self.normal_at[i] + b.nb];
        let mut s = 0.0;
        for k in 0..b.nb {
            s += a[k] * y[b.y + k];
        }
        s
    }
}

/// The rows of $M$ in one of the two layouts (module docs).
#[derive(Debug, Clone)]
pub(crate) enum Rows {
    /// $M$ row-major, $r \times n$.
    Dense(Vec<f64>),
    /// Stage basis and normals.
    Staged(Staged),
}

impl Rows {
    /// Writes $M_i$ into `out[..len]` and returns the support `len`.
    /// Staged: $\sum_k \bar a_{ik} (\tilde B_s)_k$, one contiguous update
    /// per normal entry, in order.
    pub(crate) fn row_into(&self, i: usize, n: usize, out: &mut [f64]) -> usize {
        match self {
            Rows::Dense(rows) => {
                out[..n].copy_from_slice(&rows[i * n..(i + 1) * n]);
                n
            }
            Rows::Staged(s) => s.row_into(i, out),
        }
    }

    /// $M_i v$ with the stacked block products `y` of `v` already formed
    /// ([`Rows::products`]; unused by the dense layout).
    #[inline]
    pub(crate) fn times(&self, i: usize, n: usize, v: &[f64], y: &[f64]) -> f64 {
        match self {
            Rows::Dense(rows) => dot(&rows[i * n..(i + 1) * n], v),
            Rows::Staged(s) => s.normal_dot(i, y),
        }
    }

    /// The stacked block products of `v` for every block into `y` (staged;
    /// nothing for the dense layout).
    pub(crate) fn products(&self, v: &[f64], y: &mut [f64]) {
        if let Rows::Staged(s) = self {
            for b in 0..s.blocks.len() {
                let blk = s.blocks[b];
                s.apply_block(b, v, &mut y[blk.y..blk.y + blk.nb]);
            }
        }
    }

    /// The length of the stacked products (0 for the dense layout).
    pub(crate) fn ny(&self) -> usize {
        match self {
            Rows::Dense(_) => 0,
            Rows::Staged(s) => s.ny,
        }
    }

    /// The number of blocks (0 for the dense layout).
    pub(crate) fn nblocks(&self) -> usize {
        match self {
            Rows::Dense(_) => 0,
            Rows::Staged(s) => s.blocks.len(),
        }
    }

    /// The largest rounding factor $\kappa_i = \sum_k |\bar a_{ik}|\,
    /// \|(\tilde B_s)_k\|$ over the rows (1 for the dense layout): a computed
    /// $M_i v$ is off by at most $\gamma\,\kappa_i \|v\|$ where one dot
    /// product of unit rows is off by $\gamma \|v\|$.
    pub(crate) fn kappa_max(&self) -> f64 {
        match self {
            Rows::Dense(_) => 1.0,
            Rows::Staged(s) => {
                let norms: Vec<Vec<f64>> = s
                    .blocks
                    .iter()
                    .map(|b| {
                        (0..b.nb)
                            .map(|k| {
                                let r = &s.basis[b.start + k * b.len..b.start + (k + 1) * b.len];
                                dot(r, r).sqrt()
                            })
                            .collect()
                    })
                    .collect();
                let mut worst = 1.0f64;
                for i in 0..s.row_block.len() {
                    let bi = s.row_block[i] as usize;
                    let a = &s.normals[s.normal_at[i]..s.normal_at[i] + s.blocks[bi].nb];
                    let k: f64 = a.iter().zip(&norms[bi]).map(|(x, nrm)| x.abs() * nrm).sum();
                    worst = worst.max(k);
                }
                worst
            }
        }
    }

    /// The numbers held, for [`crate::Problem::heap_bytes`].
    pub(crate) fn heap_bytes(&self) -> usize {
        let f = std::mem::size_of::<f64>();
        match self {
            Rows::Dense(r) => r.len() * f,
            Rows::Staged(s) => {
                (s.basis.len() + s.normals.len()) * f
                    + s.row_block.len() * 4
                    + s.normal_at.len() * std::mem::size_of::<usize>()
                    + s.blocks.len() * std::mem::size_of::<Block>()
            }
        }
    }
}
