//! The immutable set-up of one QP: [`Problem`] and its [`GramPolicy`].

use crate::error::{Matrix, SetupError};
use crate::linalg::{dot, forward};
use faer::linalg::cholesky::llt::factor::LltError;
use faer::{ColRef, MatRef, Side};
use std::sync::atomic::{AtomicU64, Ordering};

/// "No row" in the stage-shift map.
pub(crate) const NO_ROW: u32 = u32::MAX;

/// Rows of $G L^{-\top}$ with a norm at or below this do not depend on $x$
/// and are treated as constant rows $0 \le h_i$.
const ZERO_ROW: f64 = 1e-14;

static NEXT_ID: AtomicU64 = AtomicU64::new(1);

/// How the Gram matrix $M M^\top$ of the normalized rows is made available.
///
/// The slacks $d - Mu$ of all $r$ rows are computed from Gram columns in
/// $O(r\,|\mathcal A|)$ instead of $O(r\,n)$ per iteration, once every row
/// of the working set has its column.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, Default, serde::Serialize, serde::Deserialize,
)]
#[non_exhaustive]
pub enum GramPolicy {
    /// Each [`crate::Workspace`] computes the Gram column of a row the first
    /// time that row enters its working set ($O(rn)$, once), for up to
    /// $\min(r, 4n)$ distinct rows; after that the slacks of a working set
    /// with an uncached row come from $Mu$ directly. Memory: $r \min(r, 4n)$
    /// doubles per workspace. The first solves of a workspace are slower.
    #[default]
    Lazy,
    /// The full $r \times r$ Gram matrix is computed once at set-up
    /// ($O(r^2 n)$) and shared by every workspace: no Gram work online, so
    /// the first solve costs what later ones do. Memory: $r^2$ doubles in the
    /// [`Problem`], none in the workspaces.
    Precomputed,
}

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
    /// $w_0 = L^{-1} f_0$ (n).
    pub(crate) w0: Vec<f64>,
    /// $V = L^{-1} F$, column-major n × p (column c at `c * n..`).
    pub(crate) v: Vec<f64>,
    /// $d_0 = \nu^{-1} h_0 + M w_0$ (r).
    pub(crate) d0: Vec<f64>,
    /// $D = \nu^{-1} E + M V$, column-major r × p (column c at `c * r..`).
    pub(crate) d: Vec<f64>,
}

/// The immutable set-up of the strictly convex QP
/// $\min_x \tfrac12 x^\top H x + f^\top x$ s.t. $G x \le h$, $H \succ 0$.
///
/// It holds the Cholesky factor $H = LL^\top$, the rows of $M = G L^{-\top}$
/// normalized to unit norm with their inverse norms $\nu_i^{-1}$, optionally
/// the full Gram matrix $MM^\top$ ([`GramPolicy::Precomputed`]), the
/// parametric maps ([`Problem::with_parameter`]) and a stage-shift map for
/// warm starts ([`Problem::with_stage_shift`]). It is built once (offline),
/// is `Send + Sync`, and is typically shared by `Arc` among many
/// [`crate::Workspace`]s, each solving its own instances.
#[derive(Clone)]
pub struct Problem {
    pub(crate) id: u64,
    pub(crate) n: usize,
    pub(crate) m: usize,
    /// Cholesky factor of H, row-major lower triangle (n × n).
    pub(crate) chol: Vec<f64>,
    /// Rows of M = G L^{-T}, normalized, row-major (m × n).
    pub(crate) rows: Vec<f64>,
    /// 1 / ‖(G L^{-T})_i‖ (0 for rows that vanish).
    pub(crate) inv_norm: Vec<f64>,
    pub(crate) zero_row: Vec<bool>,
    /// The indices of the vanishing rows (`zero_row`), usually none.
    pub(crate) zero_rows: Vec<usize>,
    pub(crate) policy: GramPolicy,
    /// Full Gram matrix, column i at `i * m..(i + 1) * m` (Precomputed only).
    pub(crate) gram: Vec<f64>,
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
            .field("gram", &self.policy)
            .field("nparams", &self.nparams())
            .field("stage_shift", &!self.shift.is_empty())
            .finish()
    }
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

impl Problem {
    /// The set-up of $\min \tfrac12 x^\top H x + f^\top x$ s.t. $Gx \le h$
    /// for any later $(f, h)$. Only the lower triangle of $H$ is read.
    ///
    /// # Errors
    /// [`SetupError::NonFinite`] for a non-finite entry of $H$ or $G$ (or an
    /// overflow in $G L^{-\top}$), [`SetupError::NotPositiveDefinite`] with
    /// the failing pivot if the Cholesky factorization of $H$ fails.
    ///
    /// # Panics
    /// If $H$ is not square or $G$ has a different number of columns.
    #[track_caller]
    pub fn new(
        h: MatRef<'_, f64>,
        g: MatRef<'_, f64>,
        gram: GramPolicy,
    ) -> Result<Self, SetupError> {
        let n = h.nrows();
        assert_eq!(h.ncols(), n, "H must be square");
        assert_eq!(g.ncols(), n, "G must have as many columns as H");
        first_non_finite(h, Matrix::H)?;
        first_non_finite(g, Matrix::G)?;
        let m = g.nrows();
        let llt = h.llt(Side::Lower).map_err(|e| match e {
            LltError::NonPositivePivot { index } => {
                SetupError::NotPositiveDefinite { pivot: index }
            }
        })?;
        let lf = llt.L();
        let mut chol = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..=i {
                chol[i * n + j] = lf[(i, j)];
            }
        }
        // M = G L^{-T}: row i solves L m_i = g_i (forward substitution).
        let mut rows = vec![0.0; m * n];
        let mut inv_norm = vec![0.0; m];
        let mut zero_row = vec![false; m];
        for i in 0..m {
            let r = &mut rows[i * n..(i + 1) * n];
            for k in 0..n {
                r[k] = g[(i, k)];
            }
            forward(&chol, n, r);
            if let Some(col) = r.iter().position(|v| !v.is_finite()) {
                return Err(SetupError::NonFinite { matrix: Matrix::M, row: i, col });
            }
            let norm = dot(r, r).sqrt();
            if !norm.is_finite() {
                return Err(SetupError::NonFinite { matrix: Matrix::M, row: i, col: 0 });
            }
            if norm <= ZERO_ROW {
                zero_row[i] = true;
                r.iter_mut().for_each(|v| *v = 0.0);
            } else {
                inv_norm[i] = 1.0 / norm;
                r.iter_mut().for_each(|v| *v /= norm);
            }
        }
        let zero_rows = (0..m).filter(|&i| zero_row[i]).collect();
        let mut p = Problem {
            id: NEXT_ID.fetch_add(1, Ordering::Relaxed),
            n,
            m,
            chol,
            rows,
            inv_norm,
            zero_row,
            zero_rows,
            policy: gram,
            gram: Vec::new(),
            param: None,
            shift: Vec::new(),
        };
        if gram == GramPolicy::Precomputed {
            p.gram = vec![0.0; m * m];
            for i in 0..m {
                let mi = &p.rows[i * n..(i + 1) * n];
                // The same products, in the same order, as a lazily filled
                // column; entry (r, i) equals (i, r) bit for bit (the
                // products commute and are summed in the same order), so
                // the lower half is computed and mirrored.
                for r in i..m {
                    let v = dot(&p.rows[r * n..(r + 1) * n], mi);
                    p.gram[i * m + r] = v;
                    p.gram[r * m + i] = v;
                }
            }
        }
        Ok(p)
    }

    /// Adds the parametric form $f(\theta) = f_0 + F\theta$,
    /// $h(\theta) = h_0 + E\theta$, $\theta \in \mathbb R^p$, precomputed
    /// into the least-distance data ($v_0 = L^{-1}f$ and $d$ become affine in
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
        // w0 = L⁻¹ f0, V = L⁻¹ F (column by column).
        let mut w0: Vec<f64> = (0..n).map(|i| f0[i]).collect();
        forward(&self.chol, n, &mut w0);
        let mut v = vec![0.0; n * p];
        let mut col = vec![0.0; n];
        for c in 0..p {
            for r in 0..n {
                col[r] = f[(r, c)];
            }
            forward(&self.chol, n, &mut col);
            v[c * n..(c + 1) * n].copy_from_slice(&col);
        }
        // d0 = ν⁻¹ h0 + M w0, D = ν⁻¹ E + M V (raw rows for vanishing ones).
        let mut d0 = vec![0.0; m];
        let mut d = vec![0.0; m * p];
        for i in 0..m {
            let (scale, mi) = if self.zero_row[i] {
                (1.0, None)
            } else {
                (self.inv_norm[i], Some(&self.rows[i * n..(i + 1) * n]))
            };
            d0[i] = h0[i] * scale + mi.map_or(0.0, |mi| dot(mi, &w0));
            for c in 0..p {
                let mut s = e[(i, c)] * scale;
                if let Some(mi) = mi {
                    for r in 0..n {
                        s += mi[r] * v[c * n + r];
                    }
                }
                d[c * m + i] = s;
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

    /// The Gram policy.
    pub fn gram_policy(&self) -> GramPolicy {
        self.policy
    }

    /// The heap memory held by this set-up, in bytes.
    pub fn heap_bytes(&self) -> usize {
        let f = std::mem::size_of::<f64>();
        let param = self
            .param
            .as_ref()
            .map_or(0, |p| (p.w0.len() + p.v.len() + p.d0.len() + p.d.len()) * f);
        (self.chol.len() + self.rows.len() + self.inv_norm.len() + self.gram.len()) * f
            + self.zero_row.len()
            + self.zero_rows.len() * std::mem::size_of::<usize>()
            + self.shift.len() * 4
            + param
    }
}

/// The serialized form of a [`Problem`]: every array as computed, so that a
/// deserialized set-up solves bit for bit as the original (the identity that
/// workspaces use to recognize their set-up is not stored: a deserialized
/// problem gets a fresh one). The Gram matrix is stored as its lower
/// triangle, column by column (it is symmetric bit for bit, see
/// [`Problem::new`]), and every array as one byte string ([`f64s`]).
#[derive(serde::Serialize, serde::Deserialize)]
struct ProblemData {
    n: u64,
    m: u64,
    #[serde(with = "f64s")]
    chol: Vec<f64>,
    #[serde(with = "f64s")]
    rows: Vec<f64>,
    #[serde(with = "f64s")]
    inv_norm: Vec<f64>,
    zero_row: Vec<bool>,
    policy: GramPolicy,
    #[serde(with = "f64s")]
    gram_lower: Vec<f64>,
    param: Option<ParametricData>,
    shift: Vec<u32>,
}

#[derive(serde::Serialize, serde::Deserialize)]
struct ParametricData {
    p: u64,
    #[serde(with = "f64s")]
    w0: Vec<f64>,
    #[serde(with = "f64s")]
    v: Vec<f64>,
    #[serde(with = "f64s")]
    d0: Vec<f64>,
    #[serde(with = "f64s")]
    d: Vec<f64>,
}

/// A `Vec<f64>` as the byte string of its little-endian IEEE-754 bytes,
/// which a binary format writes and reads in one block (the same wire form
/// as `polytope::serde_faer::f64s`; this crate depends on no other crate of
/// the workspace, so it keeps its own copy of these few lines).
mod f64s {
    use serde::de::{SeqAccess, Visitor};
    use serde::{Deserializer, Serializer};

    pub(super) fn serialize<S: Serializer>(v: &[f64], s: S) -> Result<S::Ok, S::Error> {
        let bytes: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
        s.serialize_bytes(&bytes)
    }

    pub(super) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
        d.deserialize_bytes(F64s)
    }

    struct F64s;

    fn decode<E: serde::de::Error>(b: &[u8]) -> Result<Vec<f64>, E> {
        if !b.len().is_multiple_of(8) {
            return Err(E::custom(format!("{} bytes are not a whole number of f64", b.len())));
        }
        Ok(b.chunks_exact(8)
            .map(|c| f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]))
            .collect())
    }

    impl<'de> Visitor<'de> for F64s {
        type Value = Vec<f64>;
        fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str("the little-endian bytes of f64 values")
        }
        fn visit_bytes<E: serde::de::Error>(self, b: &[u8]) -> Result<Vec<f64>, E> {
            decode(b)
        }
        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<f64>, A::Error> {
            let mut b = Vec::new();
            while let Some(x) = seq.next_element::<u8>()? {
                b.push(x);
            }
            decode::<A::Error>(&b)
        }
    }
}

/// [`ProblemData`] borrowed from a [`Problem`], field for field (the same
/// wire form), so that writing copies no array before encoding it.
#[derive(serde::Serialize)]
struct ProblemRef<'a> {
    n: u64,
    m: u64,
    #[serde(with = "f64s")]
    chol: &'a [f64],
    #[serde(with = "f64s")]
    rows: &'a [f64],
    #[serde(with = "f64s")]
    inv_norm: &'a [f64],
    zero_row: &'a [bool],
    policy: GramPolicy,
    #[serde(with = "f64s")]
    gram_lower: Vec<f64>,
    param: Option<ParametricRef<'a>>,
    shift: &'a [u32],
}

#[derive(serde::Serialize)]
struct ParametricRef<'a> {
    p: u64,
    #[serde(with = "f64s")]
    w0: &'a [f64],
    #[serde(with = "f64s")]
    v: &'a [f64],
    #[serde(with = "f64s")]
    d0: &'a [f64],
    #[serde(with = "f64s")]
    d: &'a [f64],
}

impl serde::Serialize for Problem {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        ProblemRef {
            n: self.n as u64,
            m: self.m as u64,
            chol: &self.chol,
            rows: &self.rows,
            inv_norm: &self.inv_norm,
            zero_row: &self.zero_row,
            policy: self.policy,
            // Empty unless the Gram matrix is precomputed (m² entries).
            gram_lower: (0..self.m)
                .filter(|_| self.gram.len() == self.m * self.m)
                .flat_map(|i| self.gram[i * self.m + i..(i + 1) * self.m].iter().copied())
                .collect(),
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
    /// entry, a positive Cholesky diagonal and the stage-shift range, so
    /// that a deserialized problem cannot make a solve index out of bounds.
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
        len("chol", d.chol.len(), n.checked_mul(n))?;
        len("rows", d.rows.len(), m.checked_mul(n))?;
        len("inv_norm", d.inv_norm.len(), Some(m))?;
        len("zero_row", d.zero_row.len(), Some(m))?;
        let gram_len = match d.policy {
            GramPolicy::Precomputed => m.checked_mul(m + 1).map(|x| x / 2),
            GramPolicy::Lazy => Some(0),
        };
        len("gram (lower triangle)", d.gram_lower.len(), gram_len)?;
        if !(d.shift.is_empty() || d.shift.len() == m) {
            return Err(format!("shift has {} entries, expected 0 or m = {m}", d.shift.len()));
        }
        if let Some(s) = d.shift.iter().find(|&&s| s != NO_ROW && s as usize >= m) {
            return Err(format!("shift names row {s}, out of range (m = {m})"));
        }
        let finite = |what: &str, v: &[f64]| match v.iter().position(|x| !x.is_finite()) {
            Some(i) => Err(format!("{what}[{i}] is not finite")),
            None => Ok(()),
        };
        finite("chol", &d.chol)?;
        finite("rows", &d.rows)?;
        finite("inv_norm", &d.inv_norm)?;
        finite("gram", &d.gram_lower)?;
        if let Some(i) = (0..n).find(|&i| d.chol[i * n + i] <= 0.0) {
            return Err(format!("the Cholesky factor has a non-positive pivot at {i}"));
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
        let zero_rows = (0..m).filter(|&i| d.zero_row[i]).collect();
        // Column i of the lower triangle holds rows i..m of column i.
        let mut gram = Vec::new();
        if d.policy == GramPolicy::Precomputed {
            gram = vec![0.0; m * m];
            let mut at = 0;
            for i in 0..m {
                for r in i..m {
                    let v = d.gram_lower[at];
                    gram[i * m + r] = v;
                    gram[r * m + i] = v;
                    at += 1;
                }
            }
        }
        Ok(Problem {
            id: NEXT_ID.fetch_add(1, Ordering::Relaxed),
            n,
            m,
            chol: d.chol,
            rows: d.rows,
            inv_norm: d.inv_norm,
            zero_row: d.zero_row,
            zero_rows,
            policy: d.policy,
            gram,
            param,
            shift: d.shift,
        })
    }
}
