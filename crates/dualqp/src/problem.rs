//! The immutable set-up of one QP: [`Problem`], in the dense or the staged
//! layout of its rows ([`crate::layout`]).

use crate::error::{Matrix, SetupError};
use crate::layout::{Rows, Staged, StagedRows};
use crate::linalg::{cholesky_reversed, dot, upper_solve};
use faer::{ColRef, MatRef};
use std::sync::atomic::{AtomicU64, Ordering};

/// "No row" in the stage-shift map.
pub(crate) const NO_ROW: u32 = u32::MAX;

/// Rows of $G U^{-\top}$ with a norm at or below this do not depend on $x$
/// and are treated as constant rows $0 \le h_i$.
const ZERO_ROW: f64 = 1e-14;

static NEXT_ID: AtomicU64 = AtomicU64::new(1);

/// The parametric form in least-distance coordinates:
/// $v_0(\theta) = w_0 + V\theta$, $d(\theta) = d_0 + D\theta$.
///
/// $V$ and $D$ are stored by columns, so that an instance is formed by $p$
/// contiguous (vectorized) updates $d \mathrel{+}= \theta_c D_{:,c}$; each
/// entry still sums its terms in the order $c = 0, 1, …$, as a row-by-row
/// dot product would.
#[derive(Debug, Clone)]
pub(crate) struct Parametric {
    pub(crate) p: usize,
    /// $w_0 = U^{-1} f_0$ (n).
    pub(crate) w0: Vec<f64>,
    /// $V = U^{-1} F$, column-major n × p (column c at `c * n..`).
    pub(crate) v: Vec<f64>,
    /// $d_0 = \nu^{-1} h_0 + M w_0$ (r).
    pub(crate) d0: Vec<f64>,
    /// $D = \nu^{-1} E + M V$, column-major r × p (column c at `c * r..`).
    pub(crate) d: Vec<f64>,
}

/// The immutable set-up of the strictly convex QP
/// $\min_x \tfrac12 x^\top H x + f^\top x$ s.t. $G x \le h$, $H \succ 0$.
///
/// It holds the reversed Cholesky factor $H = UU^\top$ ($U$ upper
/// triangular), the rows of $M = G U^{-\top}$ normalized to unit norm with
/// their inverse norms $\nu_i^{-1}$ — as a dense matrix ([`Problem::new`])
/// or as a stage basis and short normals ([`Problem::staged`]) — the
/// parametric maps ([`Problem::with_parameter`]) and a stage-shift map for
/// warm starts ([`Problem::with_stage_shift`]). No product of these factors
/// (no Gram matrix $MM^\top$) is formed. It is built once (offline), is
/// `Send + Sync`, and is typically shared by `Arc` among many
/// [`crate::Workspace`]s, each solving its own instances.
#[derive(Clone)]
pub struct Problem {
    pub(crate) id: u64,
    pub(crate) n: usize,
    pub(crate) m: usize,
    /// The reversed Cholesky factor U of H, row-major upper triangle (n × n).
    pub(crate) chol: Vec<f64>,
    /// The unit rows of M.
    pub(crate) rows: Rows,
    /// 1 / ‖(G U^{-T})_i‖ (0 for rows that vanish).
    pub(crate) inv_norm: Vec<f64>,
    pub(crate) zero_row: Vec<bool>,
    /// The indices of the vanishing rows (`zero_row`), usually none.
    pub(crate) zero_rows: Vec<usize>,
    /// The largest rounding factor of a row product (`Rows::kappa_max`).
    pub(crate) kappa: f64,
    pub(crate) param: Option<Parametric>,
    /// Row of the previous stage for each row (`NO_ROW`: none); empty when
    /// no stage-shift map was given.
    pub(crate) shift: Vec<u32>,
}

const _: () = {
    const fn assert_send_sync<T: Send + Sync>() {}
    assert_send_sync::<Problem>();
};

impl std::fmt::Debug for Problem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Problem")
            .field("nvars", &self.n)
            .field("nrows", &self.m)
            .field("layout", &self.layout())
            .field("nparams", &self.nparams())
            .field("stage_shift", &!self.shift.is_empty())
            .finish()
    }
}

/// How the rows of a [`Problem`] are held.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Layout {
    /// The $r \times n$ matrix of unit rows ([`Problem::new`]).
    Dense,
    /// A stage basis and one normal per row ([`Problem::staged`]).
    Staged {
        /// The number of blocks.
        blocks: usize,
        /// $\sum_s n_s \ell_s$, the numbers of the basis in least-distance
        /// coordinates.
        basis_len: usize,
    },
}

fn first_non_finite(a: MatRef<'_, f64>, matrix: Matrix) -> Result<(), SetupError> {
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            if !a[(i, j)].is_finite() {
                return Err(SetupError::NonFinite { matrix, row: i, col: j });
            }
        }
    }
    Ok(())
}

fn first_non_finite_col(a: ColRef<'_, f64>, matrix: Matrix) -> Result<(), SetupError> {
    match (0..a.nrows()).find(|&i| !a[i].is_finite()) {
        Some(row) => Err(SetupError::NonFinite { matrix, row, col: 0 }),
        None => Ok(()),
    }
}

/// The first non-finite entry, in row-major order, of a column-major
/// `rows × cols` matrix.
fn first_non_finite_by_rows(a: &[f64], rows: usize, cols: usize) -> Option<(usize, usize)> {
    (0..rows)
        .flat_map(|r| (0..cols).map(move |c| (r, c)))
        .find(|&(r, c)| !a[c * rows + r].is_finite())
}

/// The reversed Cholesky factor of the lower triangle of `h`.
fn factor(h: MatRef<'_, f64>) -> Result<Vec<f64>, SetupError> {
    let n = h.nrows();
    let mut lower = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..=i {
            lower[i * n + j] = h[(i, j)];
        }
    }
    cholesky_reversed(&lower, n).map_err(|pivot| SetupError::NotPositiveDefinite { pivot })
}

/// Makes row `i` of $M$ a unit row: `scaled` (its entries, or the normal
/// that defines it) divided by the row's `norm`, whose inverse goes to
/// `inv_norm[i]`; a row of norm at most `ZERO_ROW` is zeroed and marked in
/// `zero_row` (it does not depend on the variables).
///
/// # Errors
/// [`SetupError::NonFinite`] for a non-finite norm.
fn unit_row(
    i: usize,
    norm: f64,
    scaled: &mut [f64],
    inv_norm: &mut [f64],
    zero_row: &mut [bool],
) -> Result<(), SetupError> {
    if !norm.is_finite() {
        return Err(SetupError::NonFinite { matrix: Matrix::M, row: i, col: 0 });
    }
    if norm <= ZERO_ROW {
        zero_row[i] = true;
        scaled.iter_mut().for_each(|v| *v = 0.0);
    } else {
        inv_norm[i] = 1.0 / norm;
        scaled.iter_mut().for_each(|v| *v /= norm);
    }
    Ok(())
}

impl Problem {
    /// The set-up of $\min \tfrac12 x^\top H x + f^\top x$ s.t. $Gx \le h$
    /// for any later $(f, h)$, with the rows of $M = G U^{-\top}$ held as a
    /// dense matrix ($rn$ numbers). Only the lower triangle of $H$ is read.
    ///
    /// # Errors
    /// [`SetupError::NonFinite`] for a non-finite entry of $H$ or $G$ (or an
    /// overflow in $G U^{-\top}$), [`SetupError::NotPositiveDefinite`] with
    /// the failing pivot if the Cholesky factorization of $H$ fails (pivots
    /// are taken from the last variable to the first).
    ///
    /// # Panics
    /// If $H$ is not square or $G$ has a different number of columns.
    #[track_caller]
    pub fn new(h: MatRef<'_, f64>, g: MatRef<'_, f64>) -> Result<Self, SetupError> {
        let n = h.nrows();
        assert_eq!(h.ncols(), n, "H must be square");
        assert_eq!(g.ncols(), n, "G must have as many columns as H");
        first_non_finite(h, Matrix::H)?;
        first_non_finite(g, Matrix::G)?;
        let m = g.nrows();
        let chol = factor(h)?;
        // M = G U^{-T}: row i solves U m_i = g_i.
        let mut rows = vec![0.0; m * n];
        let mut inv_norm = vec![0.0; m];
        let mut zero_row = vec![false; m];
        for i in 0..m {
            let r = &mut rows[i * n..(i + 1) * n];
            for k in 0..n {
                r[k] = g[(i, k)];
            }
            upper_solve(&chol, n, r);
            if let Some(col) = r.iter().position(|v| !v.is_finite()) {
                return Err(SetupError::NonFinite { matrix: Matrix::M, row: i, col });
            }
            unit_row(i, dot(r, r).sqrt(), r, &mut inv_norm, &mut zero_row)?;
        }
        Ok(Self::assemble(n, chol, Rows::Dense(rows), inv_norm, zero_row))
    }

    /// The set-up of the same QP with rows given as factors: row $i$ of $G$
    /// is $a_i^\top B_{s(i)}$ ([`StagedRows`]). The solver keeps $\tilde B_s
    /// = B_s U^{-\top}$ (each block on its support) and the normals, never
    /// $G$, $M$ or a Gram matrix, and forms every product it needs from them.
    /// For a condensed MPC problem with $N$ stages this holds $O(N^2)$
    /// numbers instead of $O(N^3)$ for $M$ and $O(N^2)$ rows squared for the
    /// Gram matrix.
    ///
    /// # Errors
    /// As [`Problem::new`]; a non-finite basis entry is reported as
    /// [`Matrix::Basis`], a non-finite normal as [`Matrix::Normals`] (row
    /// and entry of the normal).
    ///
    /// # Panics
    /// If $H$ is not square or the basis has a different number of columns.
    #[track_caller]
    pub fn staged(h: MatRef<'_, f64>, rows: StagedRows<'_>) -> Result<Self, SetupError> {
        let n = h.nrows();
        assert_eq!(h.ncols(), n, "H must be square");
        assert_eq!(rows.basis.ncols(), n, "the basis must have as many columns as H");
        first_non_finite(h, Matrix::H)?;
        first_non_finite(rows.basis, Matrix::Basis)?;
        let mut at = 0;
        for (i, &b) in rows.row_block.iter().enumerate() {
            let nb = rows.block_sizes[b];
            if let Some(k) = rows.normals[at..at + nb].iter().position(|v| !v.is_finite()) {
                return Err(SetupError::NonFinite { matrix: Matrix::Normals, row: i, col: k });
            }
            at += nb;
        }
        let chol = factor(h)?;
        // B̃ = B U^{-T}, row by row; each block keeps the support of its rows.
        let nbasis = rows.basis.nrows();
        let mut full = vec![0.0; nbasis * n];
        for k in 0..nbasis {
            let r = &mut full[k * n..(k + 1) * n];
            for c in 0..n {
                r[c] = rows.basis[(k, c)];
            }
            upper_solve(&chol, n, r);
            if let Some(col) = r.iter().position(|v| !v.is_finite()) {
                return Err(SetupError::NonFinite { matrix: Matrix::M, row: k, col });
            }
        }
        let mut lens = Vec::with_capacity(rows.block_sizes.len());
        let mut first = 0;
        for &nb in rows.block_sizes {
            let len = (first..first + nb)
                .map(|k| {
                    full[k * n..(k + 1) * n].iter().rposition(|&v| v != 0.0).map_or(0, |c| c + 1)
                })
                .max()
                .unwrap_or(0);
            lens.push(len);
            first += nb;
        }
        let blocks = Staged::blocks(rows.block_sizes, &lens);
        let mut basis = Vec::with_capacity(blocks.iter().map(|b| b.nb * b.len).sum());
        let mut first = 0;
        for b in &blocks {
            for k in first..first + b.nb {
                basis.extend_from_slice(&full[k * n..k * n + b.len]);
            }
            first += b.nb;
        }
        let row_block: Vec<u32> = rows.row_block.iter().map(|&b| b as u32).collect();
        let normal_at = Staged::normal_offsets(&blocks, &row_block);
        let ny = rows.block_sizes.iter().sum();
        let mut staged =
            Staged { blocks, basis, row_block, normal_at, normals: rows.normals.to_vec(), ny };
        // ν_i = ‖a_iᵀ B̃_s‖; the normals are divided by it.
        let m = rows.nrows();
        let mut inv_norm = vec![0.0; m];
        let mut zero_row = vec![false; m];
        let mut row = vec![0.0; n];
        for i in 0..m {
            let len = staged.row_into(i, &mut row);
            let norm = dot(&row[..len], &row[..len]).sqrt();
            let (o, nb) = (staged.normal_at[i], staged.blocks[staged.row_block[i] as usize].nb);
            unit_row(i, norm, &mut staged.normals[o..o + nb], &mut inv_norm, &mut zero_row)?;
        }
        Ok(Self::assemble(n, chol, Rows::Staged(staged), inv_norm, zero_row))
    }

    fn assemble(
        n: usize,
        chol: Vec<f64>,
        rows: Rows,
        inv_norm: Vec<f64>,
        zero_row: Vec<bool>,
    ) -> Self {
        let m = inv_norm.len();
        let zero_rows = (0..m).filter(|&i| zero_row[i]).collect();
        let kappa = rows.kappa_max();
        Problem {
            id: NEXT_ID.fetch_add(1, Ordering::Relaxed),
            n,
            m,
            chol,
            rows,
            inv_norm,
            zero_row,
            zero_rows,
            kappa,
            param: None,
            shift: Vec::new(),
        }
    }

    /// Adds the parametric form $f(\theta) = f_0 + F\theta$,
    /// $h(\theta) = h_0 + E\theta$, $\theta \in \mathbb R^p$, precomputed
    /// into the least-distance data ($v_0 = U^{-1}f$ and $d$ become affine in
    /// $\theta$), so that [`crate::Workspace::solve_parametric`] forms an
    /// instance in $O((r + n)p)$ operations.
    ///
    /// # Errors
    /// [`SetupError::NonFinite`] naming the matrix and entry.
    ///
    /// # Panics
    /// If $f_0$ does not have $n$ entries, $F$ is not $n \times p$, $h_0$
    /// does not have $r$ entries or $E$ is not $r \times p$.
    #[track_caller]
    pub fn with_parameter(
        mut self,
        f0: ColRef<'_, f64>,
        f: MatRef<'_, f64>,
        h0: ColRef<'_, f64>,
        e: MatRef<'_, f64>,
    ) -> Result<Self, SetupError> {
        let (n, m, p) = (self.n, self.m, f.ncols());
        assert_eq!(f0.nrows(), n, "f0 must have one entry per variable");
        assert_eq!(f.nrows(), n, "F must have one row per variable");
        assert_eq!(h0.nrows(), m, "h0 must have one entry per constraint");
        assert_eq!((e.nrows(), e.ncols()), (m, p), "E must be rows × parameters");
        first_non_finite_col(f0, Matrix::F0)?;
        first_non_finite(f, Matrix::F)?;
        first_non_finite_col(h0, Matrix::H0)?;
        first_non_finite(e, Matrix::E)?;
        // w0 = U⁻¹ f0, V = U⁻¹ F (column by column).
        let mut w0: Vec<f64> = (0..n).map(|i| f0[i]).collect();
        upper_solve(&self.chol, n, &mut w0);
        let mut v = vec![0.0; n * p];
        let mut col = vec![0.0; n];
        for c in 0..p {
            for r in 0..n {
                col[r] = f[(r, c)];
            }
            upper_solve(&self.chol, n, &mut col);
            v[c * n..(c + 1) * n].copy_from_slice(&col);
        }
        // d0 = ν⁻¹ h0 + M w0, D = ν⁻¹ E + M V (raw rows for vanishing ones).
        let mut y = vec![0.0; self.rows.ny()];
        let mut d0 = vec![0.0; m];
        self.rows.products(&w0, &mut y);
        for i in 0..m {
            d0[i] = if self.zero_row[i] {
                h0[i]
            } else {
                h0[i] * self.inv_norm[i] + self.rows.times(i, n, &w0, &y)
            };
        }
        let mut d = vec![0.0; m * p];
        for c in 0..p {
            let vc = &v[c * n..(c + 1) * n];
            self.rows.products(vc, &mut y);
            for i in 0..m {
                d[c * m + i] = if self.zero_row[i] {
                    e[(i, c)]
                } else {
                    e[(i, c)] * self.inv_norm[i] + self.rows.times(i, n, vc, &y)
                };
            }
        }
        // An overflow in the derived data: report the constraint row (or,
        // for the linear term, the variable) and the parameter column.
        let bad = |row: usize, col: usize| SetupError::NonFinite {
            matrix: Matrix::LeastDistance,
            row,
            col,
        };
        if let Some((row, col)) = first_non_finite_by_rows(&v, n, p) {
            return Err(bad(row, col));
        }
        if let Some((row, col)) = first_non_finite_by_rows(&d, m, p) {
            return Err(bad(row, col));
        }
        if let Some(r) = w0.iter().chain(&d0).position(|x| !x.is_finite()) {
            return Err(bad(if r < n { r } else { r - n }, 0));
        }
        self.param = Some(Parametric { p, w0, v, d0, d });
        Ok(self)
    }

    /// Adds a stage-shift map for [`crate::WarmStart::Shifted`]: `shift[i]`
    /// is the row that row `i` becomes one stage later (e.g. the same
    /// constraint of the previous prediction stage), `None` for rows whose
    /// constraint leaves the horizon.
    ///
    /// # Panics
    /// If `shift` does not have one entry per row or names a row out of range.
    #[track_caller]
    pub fn with_stage_shift(mut self, shift: &[Option<usize>]) -> Self {
        assert_eq!(shift.len(), self.m, "the stage shift needs one entry per row");
        self.shift = shift
            .iter()
            .map(|s| match *s {
                Some(t) => {
                    assert!(t < self.m, "stage shift to row {t} out of range");
                    t as u32
                }
                None => NO_ROW,
            })
            .collect();
        self
    }

    /// The number of variables $n$.
    pub fn nvars(&self) -> usize {
        self.n
    }

    /// The number of constraint rows $r$.
    pub fn nrows(&self) -> usize {
        self.m
    }

    /// The dimension $p$ of the parameter (0 without a parametric form).
    pub fn nparams(&self) -> usize {
        self.param.as_ref().map_or(0, |p| p.p)
    }

    /// Whether [`Problem::with_parameter`] was given.
    pub fn is_parametric(&self) -> bool {
        self.param.is_some()
    }

    /// Whether [`Problem::with_stage_shift`] was given.
    pub fn has_stage_shift(&self) -> bool {
        !self.shift.is_empty()
    }

    /// How the rows are held.
    pub fn layout(&self) -> Layout {
        match &self.rows {
            Rows::Dense(_) => Layout::Dense,
            Rows::Staged(s) => Layout::Staged { blocks: s.blocks.len(), basis_len: s.basis.len() },
        }
    }

    /// The heap memory held by this set-up, in bytes.
    pub fn heap_bytes(&self) -> usize {
        let f = std::mem::size_of::<f64>();
        let param = self
            .param
            .as_ref()
            .map_or(0, |p| (p.w0.len() + p.v.len() + p.d0.len() + p.d.len()) * f);
        (self.chol.len() + self.inv_norm.len()) * f
            + self.rows.heap_bytes()
            + self.zero_row.len()
            + self.zero_rows.len() * std::mem::size_of::<usize>()
            + self.shift.len() * 4
            + param
    }
}

/// The serialized form of a [`Problem`]: the factors only (the reversed
/// Cholesky factor, the rows in their layout, the scales, the parametric
/// maps and the stage shift), every array as computed, so that a
/// deserialized set-up solves bit for bit as the original. What is derived
/// at load (the rounding factor, the offsets of the normals) is derived by
/// this crate's fixed-order kernels. The identity that workspaces use to
/// recognize their set-up is not stored: a deserialized problem gets a fresh
/// one.
#[derive(serde::Deserialize)]
struct ProblemData {
    n: u64,
    m: u64,
    #[serde(with = "wire::f64s")]
    chol: Vec<f64>,
    rows: RowsData,
    #[serde(with = "wire::f64s")]
    inv_norm: Vec<f64>,
    zero_row: Vec<bool>,
    param: Option<ParametricData>,
    shift: Vec<u32>,
}

#[derive(serde::Deserialize)]
enum RowsData {
    Dense(#[serde(with = "wire::f64s")] Vec<f64>),
    Staged {
        block_nb: Vec<u64>,
        block_len: Vec<u64>,
        #[serde(with = "wire::f64s")]
        basis: Vec<f64>,
        row_block: Vec<u32>,
        #[serde(with = "wire::f64s")]
        normals: Vec<f64>,
    },
}

#[derive(serde::Deserialize)]
struct ParametricData {
    p: u64,
    #[serde(with = "wire::f64s")]
    w0: Vec<f64>,
    #[serde(with = "wire::f64s")]
    v: Vec<f64>,
    #[serde(with = "wire::f64s")]
    d0: Vec<f64>,
    #[serde(with = "wire::f64s")]
    d: Vec<f64>,
}

/// [`ProblemData`] borrowed from a [`Problem`], field for field (the same
/// wire form), so that writing copies no array before encoding it.
#[derive(serde::Serialize)]
struct ProblemRef<'a> {
    n: u64,
    m: u64,
    #[serde(with = "wire::f64s")]
    chol: &'a [f64],
    rows: RowsRef<'a>,
    #[serde(with = "wire::f64s")]
    inv_norm: &'a [f64],
    zero_row: &'a [bool],
    param: Option<ParametricRef<'a>>,
    shift: &'a [u32],
}

#[derive(serde::Serialize)]
enum RowsRef<'a> {
    Dense(#[serde(with = "wire::f64s")] &'a [f64]),
    Staged {
        block_nb: Vec<u64>,
        block_len: Vec<u64>,
        #[serde(with = "wire::f64s")]
        basis: &'a [f64],
        row_block: &'a [u32],
        #[serde(with = "wire::f64s")]
        normals: &'a [f64],
    },
}

#[derive(serde::Serialize)]
struct ParametricRef<'a> {
    p: u64,
    #[serde(with = "wire::f64s")]
    w0: &'a [f64],
    #[serde(with = "wire::f64s")]
    v: &'a [f64],
    #[serde(with = "wire::f64s")]
    d0: &'a [f64],
    #[serde(with = "wire::f64s")]
    d: &'a [f64],
}

impl serde::Serialize for Problem {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        ProblemRef {
            n: self.n as u64,
            m: self.m as u64,
            chol: &self.chol,
            rows: match &self.rows {
                Rows::Dense(r) => RowsRef::Dense(r),
                Rows::Staged(st) => RowsRef::Staged {
                    block_nb: st.blocks.iter().map(|b| b.nb as u64).collect(),
                    block_len: st.blocks.iter().map(|b| b.len as u64).collect(),
                    basis: &st.basis,
                    row_block: &st.row_block,
                    normals: &st.normals,
                },
            },
            inv_norm: &self.inv_norm,
            zero_row: &self.zero_row,
            param: self.param.as_ref().map(|p| ParametricRef {
                p: p.p as u64,
                w0: &p.w0,
                v: &p.v,
                d0: &p.d0,
                d: &p.d,
            }),
            shift: &self.shift,
        }
        .serialize(s)
    }
}

impl<'de> serde::Deserialize<'de> for Problem {
    /// Checks every length against `n`, `m` and `p`, the finiteness of every
    /// entry, a positive Cholesky diagonal, the block structure and the
    /// stage-shift range, so that a deserialized problem cannot make a solve
    /// index out of bounds.
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error as _;
        let data = ProblemData::deserialize(d)?;
        Problem::from_data(data).map_err(D::Error::custom)
    }
}

impl Problem {
    fn from_data(d: ProblemData) -> Result<Problem, String> {
        let n = usize::try_from(d.n).map_err(|_| "n does not fit in usize".to_string())?;
        let m = usize::try_from(d.m).map_err(|_| "m does not fit in usize".to_string())?;
        let len = |what: &str, found: usize, expected: Option<usize>| match expected {
            Some(e) if e == found => Ok(()),
            _ => {
                Err(format!("{what} has {found} entries, expected {expected:?} (n = {n}, m = {m})"))
            }
        };
        let finite = |what: &str, v: &[f64]| match v.iter().position(|x| !x.is_finite()) {
            Some(i) => Err(format!("{what}[{i}] is not finite")),
            None => Ok(()),
        };
        len("chol", d.chol.len(), n.checked_mul(n))?;
        len("inv_norm", d.inv_norm.len(), Some(m))?;
        len("zero_row", d.zero_row.len(), Some(m))?;
        finite("chol", &d.chol)?;
        finite("inv_norm", &d.inv_norm)?;
        if let Some(i) = (0..n).find(|&i| d.chol[i * n + i] <= 0.0) {
            return Err(format!("the Cholesky factor has a non-positive pivot at {i}"));
        }
        let rows = match d.rows {
            RowsData::Dense(r) => {
                len("rows", r.len(), m.checked_mul(n))?;
                finite("rows", &r)?;
                Rows::Dense(r)
            }
            RowsData::Staged { block_nb, block_len, basis, row_block, normals } => {
                len("block_len", block_len.len(), Some(block_nb.len()))?;
                len("row_block", row_block.len(), Some(m))?;
                let to_usize = |v: &[u64]| -> Result<Vec<usize>, String> {
                    v.iter()
                        .map(|&x| {
                            usize::try_from(x).map_err(|_| "a block size does not fit".to_string())
                        })
                        .collect()
                };
                let (sizes, lens) = (to_usize(&block_nb)?, to_usize(&block_len)?);
                if let Some(l) = lens.iter().find(|&&l| l > n) {
                    return Err(format!("a block's support {l} exceeds n = {n}"));
                }
                if let Some(b) = row_block.iter().find(|&&b| b as usize >= sizes.len()) {
                    return Err(format!(
                        "a row names block {b}, out of range ({} blocks)",
                        sizes.len()
                    ));
                }
                let want = sizes.iter().zip(&lens).try_fold(0usize, |a, (&nb, &l)| {
                    nb.checked_mul(l).and_then(|x| a.checked_add(x))
                });
                len("basis", basis.len(), want)?;
                let want =
                    row_block.iter().try_fold(0usize, |a, &b| a.checked_add(sizes[b as usize]));
                len("normals", normals.len(), want)?;
                finite("basis", &basis)?;
                finite("normals", &normals)?;
                let blocks = Staged::blocks(&sizes, &lens);
                let normal_at = Staged::normal_offsets(&blocks, &row_block);
                let ny = sizes.iter().sum();
                Rows::Staged(Staged { blocks, basis, row_block, normal_at, normals, ny })
            }
        };
        if !(d.shift.is_empty() || d.shift.len() == m) {
            return Err(format!("shift has {} entries, expected 0 or m = {m}", d.shift.len()));
        }
        if let Some(s) = d.shift.iter().find(|&&s| s != NO_ROW && s as usize >= m) {
            return Err(format!("shift names row {s}, out of range (m = {m})"));
        }
        let param = match d.param {
            None => None,
            Some(p) => {
                let pp = usize::try_from(p.p).map_err(|_| "p does not fit in usize".to_string())?;
                len("param.w0", p.w0.len(), Some(n))?;
                len("param.v", p.v.len(), n.checked_mul(pp))?;
                len("param.d0", p.d0.len(), Some(m))?;
                len("param.d", p.d.len(), m.checked_mul(pp))?;
                finite("param.w0", &p.w0)?;
                finite("param.v", &p.v)?;
                finite("param.d0", &p.d0)?;
                finite("param.d", &p.d)?;
                Some(Parametric { p: pp, w0: p.w0, v: p.v, d0: p.d0, d: p.d })
            }
        };
        let mut problem = Self::assemble(n, d.chol, rows, d.inv_norm, d.zero_row);
        problem.param = param;
        problem.shift = d.shift;
        Ok(problem)
    }
}
