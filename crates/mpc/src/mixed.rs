//! Stage rows on the state and both inputs around a sample: rate limits,
//! mixed state–input rows and outputs with feedthrough.
//!
//! This module owns [`MixedRows`], rows $a_i^\top (x_k, u_{k-1}, u_k) \le
//! b_i$ imposed at every stage $k = 0..N$ of problem (9), and their
//! tightening [`MixedTightening`].
//!
//! # Which input a row sees
//! A row at stage $k$ is on $(z_k, v_k) = (x_k, u_{k-1}, u_k)$: the
//! expanded state $z_k$ of eq. (8) and the input $u_k$ decided at step $k$
//! (applied at $kT + \delta$). A rate limit $lo \le u_k - u_{k-1} \le hi$ is
//! the row $(0, -e_i, e_i)$; an output $y_k = C x_k + D u_k$ (the
//! discrete-time convention of MPT3 and do-mpc: the input of step $k$) is
//! the row $(C, 0, D)$. The input in force at the sample instant $kT$ itself
//! is $u_{k-1}$ (for $\delta > 0$); a row on $(x_k, u_{k-1})$ is a row of
//! $\mathcal Z$ and belongs there.
//!
//! # Tightening
//! With $h_i = (h_{z,i}, h_{v,i})$ split over $(z, v)$, the shifted
//! candidate of eq. (15) moves stage $j$ of step $k+1$ by $(L_j\hat F\hat
//! w, K_j L_j \hat F \hat w)$ from stage $j + 1$ of step $k$, so a row's
//! direction at that step is $\eta_{j,i} = \hat F^\top L_j^\top (h_{z,i} +
//! K_j^\top h_{v,i})$, and the rows follow the recursion of eq. (10) with
//! these directions ([`crate::tighten`]):
//! $c_0 = d_0 = 0$, $g_{0,i} = h_{\bar{\mathcal E}}(\hat F^\top h_{z,i})$
//! (only the $x$ part of a row carries an estimation error: $u_{k-1}$ and
//! $u_k$ are known exactly), and for $j = 0..N-1$
//! $c_{j+1} = c_j + h_{\mathcal W}(\eta_{j})$,
//! $d_{j+1} = d_j + g_j + h_{\bar{\mathcal E}}(-\eta_{j})$,
//! $g_{j+1} = h_{\bar{\mathcal E}}(A^\top\eta_{j})$.
//! A rate row has $\hat F^\top h_z = 0$: it is exact at stage 0.
//!
//! # Terminal stage
//! At stage $N$ of step $k + 1$ the candidate input is $\kappa(z)$ of the
//! terminal set, so Theorem 1 needs $(z, \kappa(z))$ to meet the rows of
//! stage $N$ for every $z \in \mathcal C$. With $\kappa(z) = K z$ (the
//! terminal gain) that is a row on $z$: $(h_z + K^\top h_v)^\top z \le b -
//! c_N - \varepsilon d_N - \varepsilon g_N$, which [`MixedTightening::terminal_rows`]
//! adds to $\mathcal Z_N(\varepsilon, \varepsilon)$ before the terminal set
//! is computed inside it (eq. 13b). An RCI set with another control law
//! would need the rows in its predecessor operator: a problem with mixed
//! rows therefore takes the maximal RPI set of the LQR loop
//! ([`crate::TerminalChoice::MaxRpiLqr`]) and refuses the other methods
//! ([`crate::Error::MixedRowsTerminal`]).

use crate::disturbance::Disturbance;
use crate::error::{Error, Result};
use crate::error_shape::ErrorShape;
use faer::{Col, Mat, MatRef};
use polytope::Support;

/// Rows $a_i^\top (x_k, u_{k-1}, u_k) \le b_i$ at every stage $k = 0..N$
/// (module docs); none by default.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MixedRows {
    #[serde(with = "polytope::serde_faer::mat")]
    a: Mat<f64>,
    #[serde(with = "polytope::serde_faer::col")]
    b: Col<f64>,
}

impl Default for MixedRows {
    /// No rows.
    fn default() -> Self {
        MixedRows { a: Mat::zeros(0, 0), b: Col::zeros(0) }
    }
}

impl MixedRows {
    /// The rows `a` ($r \times (n + 2m)$, columns $x$, $u_{k-1}$, $u_k$) with
    /// right-hand sides `b`.
    ///
    /// # Errors
    /// [`Error::Shape`] if `b` has another length; [`Error::NonFinite`] for
    /// a NaN or infinite entry.
    pub fn new(a: Mat<f64>, b: Col<f64>) -> Result<Self> {
        if b.nrows() != a.nrows() {
            return Err(Error::Shape {
                what: "mixed-row bounds",
                expected: a.nrows(),
                found: b.nrows(),
            });
        }
        crate::error::check_finite("mixed rows", a.as_ref())?;
        if let Some(i) = (0..b.nrows()).find(|&i| !b[i].is_finite()) {
            return Err(Error::NonFinite { what: "mixed-row bounds", row: i, col: 0 });
        }
        Ok(MixedRows { a, b })
    }

    /// The rate limits $lo \le u_k - u_{k-1} \le hi$ of a plant with `n`
    /// states and `m = lo.len()` inputs, as rows `(0, -e_i, e_i) ≤ hi_i` and
    /// `(0, e_i, -e_i) ≤ -lo_i`, input by input.
    ///
    /// # Errors
    /// As [`MixedRows::new`]; [`Error::Shape`] if `hi` has another length.
    pub fn rate_limits(n: usize, lo: &[f64], hi: &[f64]) -> Result<Self> {
        let m = lo.len();
        if hi.len() != m {
            return Err(Error::Shape { what: "rate-limit bounds", expected: m, found: hi.len() });
        }
        let a = Mat::from_fn(2 * m, n + 2 * m, |r, c| {
            let (i, sign) = (r / 2, if r % 2 == 0 { 1.0 } else { -1.0 });
            match c {
                c if c == n + i => -sign,
                c if c == n + m + i => sign,
                _ => 0.0,
            }
        });
        let b = Col::from_fn(2 * m, |r| if r % 2 == 0 { hi[r / 2] } else { -lo[r / 2] });
        Self::new(a, b)
    }

    /// These rows followed by those of `other` (same width).
    ///
    /// # Errors
    /// [`Error::Shape`] if the widths differ (an empty side takes the other's).
    pub fn stacked(self, other: MixedRows) -> Result<Self> {
        if self.is_empty() {
            return Ok(other);
        }
        if other.is_empty() {
            return Ok(self);
        }
        if self.a.ncols() != other.a.ncols() {
            return Err(Error::Shape {
                what: "mixed-row width",
                expected: self.a.ncols(),
                found: other.a.ncols(),
            });
        }
        let (r0, r1) = (self.a.nrows(), other.a.nrows());
        let a = Mat::from_fn(r0 + r1, self.a.ncols(), |i, j| {
            if i < r0 { self.a[(i, j)] } else { other.a[(i - r0, j)] }
        });
        let b = Col::from_fn(r0 + r1, |i| if i < r0 { self.b[i] } else { other.b[i - r0] });
        Ok(MixedRows { a, b })
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.a.nrows() == 0
    }
    /// The number of rows.
    pub fn nrows(&self) -> usize {
        self.a.nrows()
    }
    /// The row normals on $(x_k, u_{k-1}, u_k)$.
    pub fn a(&self) -> MatRef<'_, f64> {
        self.a.as_ref()
    }
    /// The right-hand sides.
    pub fn b(&self) -> &Col<f64> {
        &self.b
    }

    /// Checks the width $n + 2m$ (any width when there are no rows).
    ///
    /// # Errors
    /// [`Error::Shape`].
    pub fn check_width(&self, n: usize, m: usize) -> Result<()> {
        if !self.is_empty() && self.a.ncols() != n + 2 * m {
            return Err(Error::Shape {
                what: "mixed-row columns (n + 2m)",
                expected: n + 2 * m,
                found: self.a.ncols(),
            });
        }
        Ok(())
    }
}

/// The tightening of [`MixedRows`] at stages $0..N$ (module docs).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MixedTightening {
    rows: MixedRows,
    /// $c_j, d_j, g_j$ in columns $j = 0..N$.
    #[serde(with = "polytope::serde_faer::mat")]
    c: Mat<f64>,
    #[serde(with = "polytope::serde_faer::mat")]
    d: Mat<f64>,
    #[serde(with = "polytope::serde_faer::mat")]
    g: Mat<f64>,
}

/// The parts of a mode a [`MixedTightening`] is computed from.
pub(crate) struct MixedInputs<'a> {
    /// The plant's $A$.
    pub a: MatRef<'a, f64>,
    /// $\hat F$.
    pub f_hat: MatRef<'a, f64>,
    /// $L_0, …, L_N$.
    pub ls: &'a [Mat<f64>],
    /// $K_0, …, K_{N-1}$.
    pub gains: &'a [Mat<f64>],
}

impl MixedTightening {
    /// The coefficients of `rows` for a mode with unit error set `shape`.
    ///
    /// # Errors
    /// [`Error::BadDisturbance`] if $h_{\mathcal W}$ is not finite in a
    /// needed direction; those of the support functions.
    pub(crate) fn new(
        rows: &MixedRows,
        p: &MixedInputs<'_>,
        w: &Disturbance,
        shape: &ErrorShape,
    ) -> Result<Self> {
        let n_h = p.ls.len() - 1;
        let r = rows.nrows();
        let (mut c, mut d, mut g) =
            (Mat::zeros(r, n_h + 1), Mat::zeros(r, n_h + 1), Mat::zeros(r, n_h + 1));
        if r == 0 {
            return Ok(MixedTightening { rows: rows.clone(), c, d, g });
        }
        let g_all = Self::g_columns(rows, p, shape)?;
        for j in 0..n_h {
            let dirs = Self::directions(rows, p, j);
            let hw = w.support_many(dirs.as_ref())?;
            for i in 0..r {
                if !hw[i].is_finite() {
                    return Err(Error::BadDisturbance { stage: j + 1, row: i, value: hw[i] });
                }
                let neg: Col<f64> = -dirs.col(i).to_owned();
                let he = match shape {
                    ErrorShape::Ball(_) => shape.support(dirs.col(i))?,
                    _ => shape.support(neg.as_ref())?,
                };
                c[(i, j + 1)] = c[(i, j)] + hw[i];
                d[(i, j + 1)] = d[(i, j)] + g_all[(i, j)] + he;
            }
        }
        g.copy_from(&g_all);
        Ok(MixedTightening { rows: rows.clone(), c, d, g })
    }

    /// Column $j$: the directions $\eta_{j,i} = (L_j \hat F)^\top (h_{z,i} +
    /// K_j^\top h_{v,i})$.
    fn directions(rows: &MixedRows, p: &MixedInputs<'_>, j: usize) -> Mat<f64> {
        let nz = p.f_hat.nrows();
        let hz = rows.a.as_ref().subcols(0, nz);
        let hv = rows.a.as_ref().subcols(nz, rows.a.ncols() - nz);
        let q: Mat<f64> = hz.transpose() + p.gains[j].transpose() * hv.transpose();
        (&p.ls[j] * p.f_hat).transpose() * q
    }

    /// The coefficients $g_j$ of $\varepsilon_k$, $j = 0..N$, for the unit
    /// error set `shape` (of the current mode: eq. 10a and the newest step).
    pub(crate) fn g_columns(
        rows: &MixedRows,
        p: &MixedInputs<'_>,
        shape: &ErrorShape,
    ) -> Result<Mat<f64>> {
        let n_h = p.ls.len() - 1;
        let nz = p.f_hat.nrows();
        let r = rows.nrows();
        let mut g = Mat::zeros(r, n_h + 1);
        if r == 0 {
            return Ok(g);
        }
        let hz = rows.a.as_ref().subcols(0, nz.min(rows.a.ncols()));
        let eta0: Mat<f64> = p.f_hat.transpose() * hz.transpose();
        for i in 0..r {
            g[(i, 0)] = shape.support(eta0.col(i))?;
        }
        for j in 0..n_h {
            let adirs: Mat<f64> = p.a.transpose() * Self::directions(rows, p, j);
            for i in 0..r {
                g[(i, j + 1)] = shape.support(adirs.col(i))?;
            }
        }
        Ok(g)
    }

    /// The rows.
    pub fn rows(&self) -> &MixedRows {
        &self.rows
    }
    /// The number of stages $N + 1$ the coefficients cover.
    pub(crate) fn stages(&self) -> usize {
        self.c.ncols()
    }
    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// $b - c_j - \varepsilon d_j - \varepsilon_k g_j$, the right-hand sides
    /// at stage $j$.
    ///
    /// # Panics
    /// If `j > N`.
    #[track_caller]
    pub fn stage_rhs(&self, j: usize, eps_k: f64, eps: f64) -> Col<f64> {
        let b = &self.rows.b;
        Col::from_fn(b.nrows(), |i| {
            b[i] - self.c[(i, j)] - eps * self.d[(i, j)] - eps_k * self.g[(i, j)]
        })
    }

    /// $g_j$. # Panics if `j > N`.
    #[track_caller]
    pub fn g(&self, j: usize) -> Col<f64> {
        self.g.col(j).to_owned()
    }

    /// The rows of stage $N$ under $v = K z$ (`gain` $K$, $m \times (n+m)$)
    /// as rows on $z$ with their right-hand sides at $(\varepsilon,
    /// \varepsilon)$: what the terminal set must meet (module docs).
    pub fn terminal_rows(&self, gain: MatRef<'_, f64>, eps: f64) -> (Mat<f64>, Col<f64>) {
        let nz = gain.ncols();
        let hz = self.rows.a.as_ref().subcols(0, nz);
        let hv = self.rows.a.as_ref().subcols(nz, self.rows.a.ncols() - nz);
        let rows: Mat<f64> = hz + hv * gain;
        (rows, self.stage_rhs(self.stages() - 1, eps, eps))
    }

    /// Checks the shapes of deserialized data against $n + m$ = `nz` and
    /// `m` inputs and $N + 1$ stages.
    pub(crate) fn check_shapes(&self, nz: usize, m: usize, stages: usize) -> Result<()> {
        let r = self.rows.nrows();
        let checks = [
            (
                "mixed-row columns",
                self.rows.a.ncols(),
                if r == 0 { self.rows.a.ncols() } else { nz + m },
            ),
            ("mixed-row bounds", self.rows.b.nrows(), r),
            ("mixed c rows", self.c.nrows(), r),
            ("mixed d rows", self.d.nrows(), r),
            ("mixed g rows", self.g.nrows(), r),
            ("mixed c stages", self.c.ncols(), stages),
            ("mixed d stages", self.d.ncols(), stages),
            ("mixed g stages", self.g.ncols(), stages),
        ];
        for (what, found, expected) in checks {
            if found != expected {
                return Err(Error::Shape { what, expected, found });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests;
