//! Constraint tightening as precomputed affine functions of the error bounds.
//!
//! This module owns [`Tightening`], paper eq. (10), (12) and (14). For a
//! mode δ with candidate transition matrices $L_j$ (eq. 11) and
//! $\mathcal Z = \{z : H z \le b\}$ with rows $h_i$, every tightened set has
//! the form
//! $$\mathcal Z_j(\varepsilon_k, \varepsilon) = \{z : H z \le b - c_j -
//! \varepsilon d_j - \varepsilon_k g_j\},$$
//! and the terminal set $\mathcal Z_f(\varepsilon_k, \varepsilon) =
//! \mathcal C \ominus L_N \hat F \widehat{\mathcal W}(\varepsilon_k,
//! \varepsilon)$ the same form on the rows of $\mathcal C$.
//!
//! # Derivation
//! With $\|\cdot\|_*$ the dual of the error norm, $h_{\mathcal
//! E(\varepsilon)}(\eta) = \varepsilon\|\eta\|_*$ and (Section VI-A)
//! $h_{\widehat{\mathcal W}(\varepsilon_k, \varepsilon)}(\eta) =
//! h_{\mathcal W}(\eta) + \varepsilon_k\|A^\top\eta\|_* +
//! \varepsilon\|\eta\|_*$. Let $\eta_{j,i} = \hat F^\top L_j^\top h_i$.
//! - (10a) $\mathcal Z_0 = \mathcal Z \ominus \hat F\mathcal E(\varepsilon_k)$:
//!   $c_0 = d_0 = 0$, $g_{0,i} = \|\hat F^\top h_i\|_*$.
//! - (10b) $\mathcal Z_{j+1}(\varepsilon_k, \varepsilon) = \mathcal
//!   Z_j(\varepsilon, \varepsilon) \ominus L_j\hat F\widehat{\mathcal
//!   W}(\varepsilon_k, \varepsilon)$. Inside the recursion both arguments of
//!   $\mathcal Z_j$ are ε, so its ε-coefficient is $d_j + g_j$:
//!   $c_{j+1} = c_j + h_{\mathcal W}(\eta_{j,i})$,
//!   $d_{j+1} = d_j + g_j + \|\eta_{j,i}\|_*$,
//!   $g_{j+1} = \|A^\top\eta_{j,i}\|_*$ (only the newest step sees
//!   $\varepsilon_k$).
//! - (12) on the rows $h^f_i$ of $\mathcal C$ with $\eta = \hat F^\top
//!   L_N^\top h^f_i$: $c_f = h_{\mathcal W}(\eta)$, $d_f = \|\eta\|_*$,
//!   $g_f = \|A^\top \eta\|_*$.
//!
//! # Other error shapes
//! For $\mathcal E(\varepsilon) = \varepsilon\bar{\mathcal E}$ with any
//! compact convex unit set $\bar{\mathcal E} \ni 0$
//! ([`ErrorShape`]: a box of radii per state, a weighted ball, a polytope),
//! the same recursion holds with the support function
//! $h_{\bar{\mathcal E}}$ in place of the dual norm:
//! $g_{0,i} = h_{\bar{\mathcal E}}(\hat F^\top h_i)$,
//! $d_{j+1} = d_j + g_j + h_{\bar{\mathcal E}}(-\eta_{j,i})$ (the term
//! $-\mathcal E(\varepsilon)$ of $\widehat{\mathcal W}$),
//! $g_{j+1} = h_{\bar{\mathcal E}}(A^\top\eta_{j,i})$, and likewise on the
//! rows of $\mathcal C$. The $g$'s belong to the *current* mode's shape:
//! a pair whose current mode has another shape takes them from
//! [`Tightening::g_for`]. For a ball, $h(-\eta) = h(\eta) = \|\eta\|_*$
//! and every vector is the dual-norm one above, bit for bit.
//!
//! Each Pontryagin difference of an H-polytope by a set $V$ shifts row $i$ by
//! $h_V(h_i)$, exactly, whatever redundancy the H-representation has, so
//! these vectors reproduce the explicit differences exactly.

use crate::disturbance::Disturbance;
use crate::error::{Error, Result};
use crate::error_shape::ErrorShape;
use faer::{Col, Mat, MatRef};
use polytope::{Norm, Polytope, Support};

/// The tightening coefficients of one set of rows.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
struct Coeffs {
    #[serde(with = "polytope::serde_faer::col")]
    c: Col<f64>,
    #[serde(with = "polytope::serde_faer::col")]
    d: Col<f64>,
    #[serde(with = "polytope::serde_faer::col")]
    g: Col<f64>,
}

/// Terminal-set coefficients (eq. 12) on the rows of $\mathcal C(\delta, \varepsilon)$.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TerminalTightening {
    set: Polytope,
    coeffs: Coeffs,
}

impl TerminalTightening {
    /// The invariant set $\mathcal C$ whose rows are tightened.
    pub fn invariant_set(&self) -> &Polytope {
        &self.set
    }
    /// $c_f$, from $\mathcal W$.
    pub fn c(&self) -> &Col<f64> {
        &self.coeffs.c
    }
    /// $d_f$, the coefficient of ε.
    pub fn d(&self) -> &Col<f64> {
        &self.coeffs.d
    }
    /// $g_f$, the coefficient of $\varepsilon_k$.
    pub fn g(&self) -> &Col<f64> {
        &self.coeffs.g
    }
}

/// Per-mode tightening vectors $c_j, d_j, g_j$ ($j = 0..N$) and, once a
/// terminal set is attached, $c_f, d_f, g_f$.
#[derive(Clone, serde::Serialize, serde::Deserialize)]
pub struct Tightening {
    z: Polytope,
    stages: Vec<Coeffs>,
    terminal: Option<TerminalTightening>,
    #[serde(with = "polytope::serde_faer::mat")]
    a: Mat<f64>,
    #[serde(with = "polytope::serde_faer::mat")]
    lf_n: Mat<f64>,
    #[serde(with = "crate::disturbance::disturbance_serde")]
    w: Disturbance,
    /// Serialized as the [`Norm`] it generalizes for a ball (same bytes).
    shape: ErrorShape,
}

impl std::fmt::Debug for Tightening {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Tightening")
            .field("rows", &self.z.nrows())
            .field("horizon", &self.horizon())
            .field("shape", &self.shape)
            .field("terminal_rows", &self.terminal.as_ref().map(|t| t.set.nrows()))
            .finish()
    }
}

/// `(c, d, g)` for rows `h` (r × nz) pushed through `m = L F̂` (nz × n).
fn coeffs_for(
    h: MatRef<'_, f64>,
    m: MatRef<'_, f64>,
    a: MatRef<'_, f64>,
    w: &dyn Support,
    shape: &ErrorShape,
    stage: usize,
) -> Result<Coeffs> {
    // Column i is η_i = mᵀ h_i.
    let dirs: Mat<f64> = m.transpose() * h.transpose();
    let adirs: Mat<f64> = a.transpose() * &dirs;
    let hw = w.support_many(dirs.as_ref())?;
    for i in 0..hw.nrows() {
        if !hw[i].is_finite() {
            return Err(Error::BadDisturbance { stage, row: i, value: hw[i] });
        }
    }
    // −ε·Ē of Ŵ enters as h(−η) (a ball is symmetric: ‖η‖_*, no negation).
    let d = match shape {
        ErrorShape::Ball(_) => supports(shape, &dirs)?,
        _ => supports(shape, &(-&dirs))?,
    };
    let g = supports(shape, &adirs)?;
    Ok(Coeffs { c: hw, d, g })
}

/// $g_{0,i} = h_{\bar{\mathcal E}}(\hat F^\top h_i)$ (eq. 10a) for the rows
/// $h_i$ of `h`.
fn stage0_g(h: MatRef<'_, f64>, f_hat: MatRef<'_, f64>, shape: &ErrorShape) -> Result<Col<f64>> {
    let mut g0 = Col::zeros(h.nrows());
    for i in 0..h.nrows() {
        let eta: Col<f64> = f_hat.transpose() * h.row(i).transpose();
        g0[i] = shape.support(eta.as_ref())?;
    }
    Ok(g0)
}

/// $h_{\bar{\mathcal E}}$ of every column of `dirs`.
fn supports(shape: &ErrorShape, dirs: &Mat<f64>) -> Result<Col<f64>> {
    let mut out = Col::zeros(dirs.ncols());
    for i in 0..dirs.ncols() {
        out[i] = shape.support(dirs.col(i))?;
    }
    Ok(out)
}

impl Tightening {
    /// Precomputes $c_j, d_j, g_j$ for $j = 0..N$ where `ls = [L_0, …, L_N]`.
    ///
    /// `a` is the plant's discrete $A = e^{A_c T}$ ($n \times n$), `f_hat` is
    /// $\hat F$, `w` bounds $w_k$ and `shape` is the unit error set
    /// $\bar{\mathcal E}$ of the mode, $\mathcal E(\varepsilon) =
    /// \varepsilon\bar{\mathcal E}$ (a [`Norm`] for the paper's balls).
    /// $d_j$ and $g_j$ are support values of $\bar{\mathcal E}$ (for a ball,
    /// the dual norms of the module docs).
    ///
    /// # Algorithm
    /// The recursion in the module docs (paper eq. 10, 14), one batch of
    /// support evaluations of $\mathcal W$ per stage.
    ///
    /// # Errors
    /// [`Error::BadDisturbance`] if $h_{\mathcal W}$ is not finite in a
    /// needed direction, [`Error::Support`] if it fails.
    ///
    /// # Panics
    /// If the shapes disagree or `ls` is empty.
    #[track_caller]
    pub fn new(
        z: &Polytope,
        a: MatRef<'_, f64>,
        f_hat: MatRef<'_, f64>,
        ls: &[Mat<f64>],
        w: Disturbance,
        shape: impl Into<ErrorShape>,
    ) -> Result<Self> {
        let shape = shape.into();
        let n = a.nrows();
        assert!(!ls.is_empty(), "Tightening: need at least L_0");
        assert_eq!(a.ncols(), n, "Tightening: A must be square");
        assert_eq!(f_hat.ncols(), n, "Tightening: F̂ has the wrong number of columns");
        assert_eq!(z.dim(), f_hat.nrows(), "Tightening: Z has the wrong dimension");
        assert_eq!(w.dim(), n, "Tightening: W has the wrong dimension");
        shape.validate(n)?;
        let h = z.a();
        let r = z.nrows();
        let mut stages = Vec::with_capacity(ls.len());
        // Stage 0 (10a): only Z ⊖ F̂E(ε_k).
        let g0 = stage0_g(h, f_hat, &shape)?;
        stages.push(Coeffs { c: Col::zeros(r), d: Col::zeros(r), g: g0 });
        for (j, l) in ls.iter().enumerate().take(ls.len() - 1) {
            assert_eq!(
                (l.nrows(), l.ncols()),
                (z.dim(), z.dim()),
                "Tightening: L_j has the wrong shape"
            );
            let lf = l * f_hat;
            let step = coeffs_for(h, lf.as_ref(), a, &*w, &shape, j + 1)?;
            let prev = &stages[j];
            let c = &prev.c + &step.c;
            let d = &prev.d + &prev.g + &step.d;
            stages.push(Coeffs { c, d, g: step.g });
        }
        let lf_n = &ls[ls.len() - 1] * f_hat;
        Ok(Tightening { z: z.clone(), stages, terminal: None, a: a.to_owned(), lf_n, w, shape })
    }

    /// Attaches the terminal invariant set $\mathcal C(\delta, \varepsilon)$
    /// and precomputes $c_f, d_f, g_f$ (eq. 12).
    ///
    /// # Errors
    /// As [`Tightening::new`].
    ///
    /// # Panics
    /// If `c.dim()` differs from the dimension of $z$.
    #[track_caller]
    pub fn with_terminal(mut self, c: &Polytope) -> Result<Self> {
        assert_eq!(c.dim(), self.z.dim(), "Tightening: C has the wrong dimension");
        let coeffs = coeffs_for(
            c.a(),
            self.lf_n.as_ref(),
            self.a.as_ref(),
            &*self.w,
            &self.shape,
            self.horizon() + 1,
        )?;
        self.terminal = Some(TerminalTightening { set: c.clone(), coeffs });
        Ok(self)
    }

    /// The number of stages $N + 1$ (0 for malformed data).
    pub(crate) fn horizon_len(&self) -> usize {
        self.stages.len()
    }

    /// Checks the shapes of deserialized data against $n + m$ = `nz`.
    pub(crate) fn check_shapes(&self, nz: usize) -> crate::Result<()> {
        let r = self.z.nrows();
        let mut checks: Vec<(&'static str, usize, usize)> = vec![
            ("constraint dimension", self.z.dim(), nz),
            ("A rows", self.a.nrows(), self.a.ncols()),
            ("error shape dimension", self.shape.dim().unwrap_or(self.a.nrows()), self.a.nrows()),
        ];
        for s in &self.stages {
            checks.extend([
                ("c_j rows", s.c.nrows(), r),
                ("d_j rows", s.d.nrows(), r),
                ("g_j rows", s.g.nrows(), r),
            ]);
        }
        if let Some(t) = &self.terminal {
            let rc = t.set.nrows();
            checks.extend([
                ("invariant set dimension", t.set.dim(), nz),
                ("c_f rows", t.coeffs.c.nrows(), rc),
                ("d_f rows", t.coeffs.d.nrows(), rc),
                ("g_f rows", t.coeffs.g.nrows(), rc),
            ]);
        } else {
            checks.push(("terminal tightening", 0, 1));
        }
        for (what, found, expected) in checks {
            if found != expected {
                return Err(crate::Error::Shape { what, expected, found });
            }
        }
        Ok(())
    }

    /// The horizon $N$ (the last stage index).
    pub fn horizon(&self) -> usize {
        self.stages.len() - 1
    }
    /// $\mathcal Z$, whose rows every stage set shares.
    pub fn constraints(&self) -> &Polytope {
        &self.z
    }
    /// The unit error set $\bar{\mathcal E}$ of the mode ($d_j$, $g_j$ are
    /// its support values).
    pub fn shape(&self) -> &ErrorShape {
        &self.shape
    }
    /// $L_N \hat F$.
    pub fn lf_n(&self) -> MatRef<'_, f64> {
        self.lf_n.as_ref()
    }
    /// $c_j$. # Panics if `j > N`.
    #[track_caller]
    pub fn c(&self, j: usize) -> &Col<f64> {
        &self.stages[j].c
    }
    /// $d_j$. # Panics if `j > N`.
    #[track_caller]
    pub fn d(&self, j: usize) -> &Col<f64> {
        &self.stages[j].d
    }
    /// $g_j$. # Panics if `j > N`.
    #[track_caller]
    pub fn g(&self, j: usize) -> &Col<f64> {
        &self.stages[j].g
    }
    /// The terminal coefficients, once attached.
    pub fn terminal(&self) -> Option<&TerminalTightening> {
        self.terminal.as_ref()
    }

    /// $b - c_j - \varepsilon d_j - \varepsilon_k g_j$, the right-hand side of
    /// $\mathcal Z_j(\varepsilon_k, \varepsilon)$ on the rows of $\mathcal Z$.
    ///
    /// # Panics
    /// If `j > N`.
    #[track_caller]
    pub fn stage_rhs(&self, j: usize, eps_k: f64, eps: f64) -> Col<f64> {
        let s = &self.stages[j];
        let b = self.z.b();
        Col::from_fn(b.nrows(), |i| b[i] - s.c[i] - eps * s.d[i] - eps_k * s.g[i])
    }

    /// $\mathcal Z_j(\varepsilon_k, \varepsilon)$ as a polytope.
    ///
    /// # Panics
    /// If `j > N` or an ε is not finite.
    #[track_caller]
    pub fn stage_set(&self, j: usize, eps_k: f64, eps: f64) -> Polytope {
        assert!(eps_k.is_finite() && eps.is_finite(), "Tightening: ε must be finite");
        match self.z.with_rhs(self.stage_rhs(j, eps_k, eps)) {
            Ok(p) => p,
            // The rhs is finite by construction (finite b, c, d, g and ε).
            Err(_) => unreachable!("finite right-hand side"),
        }
    }

    /// $b_{\mathcal C} - c_f - \varepsilon d_f - \varepsilon_k g_f$, the
    /// right-hand side of $\mathcal Z_f(\varepsilon_k, \varepsilon)$ on the
    /// rows of $\mathcal C$.
    ///
    /// # Panics
    /// If no terminal set is attached.
    #[track_caller]
    pub fn terminal_rhs(&self, eps_k: f64, eps: f64) -> Col<f64> {
        let t = self.terminal.as_ref().expect("Tightening: no terminal set attached");
        let b = t.set.b();
        let s = &t.coeffs;
        Col::from_fn(b.nrows(), |i| b[i] - s.c[i] - eps * s.d[i] - eps_k * s.g[i])
    }

    /// $\mathcal Z_f(\varepsilon_k, \varepsilon)$ as a polytope.
    ///
    /// # Panics
    /// If no terminal set is attached or an ε is not finite.
    #[track_caller]
    pub fn terminal_set(&self, eps_k: f64, eps: f64) -> Polytope {
        assert!(eps_k.is_finite() && eps.is_finite(), "Tightening: ε must be finite");
        let rhs = self.terminal_rhs(eps_k, eps);
        let t = self.terminal.as_ref().expect("Tightening: no terminal set attached");
        match t.set.with_rhs(rhs) {
            Ok(p) => p,
            // The rhs is finite by construction.
            Err(_) => unreachable!("finite right-hand side"),
        }
    }

    /// $\widehat{\mathcal W}(\varepsilon_k, \varepsilon) = \mathcal W \oplus
    /// A\mathcal E(\varepsilon_k) \oplus (-\mathcal E(\varepsilon))$ as a lazy
    /// support-function set in $\mathbb R^n$.
    ///
    /// # Errors
    /// If an ε is negative or not finite.
    pub fn w_hat(&self, eps_k: f64, eps: f64) -> Result<polytope::SumOf> {
        w_hat_shaped(self.w.clone(), self.a.as_ref(), (&self.shape, eps_k), (&self.shape, eps))
    }

    /// The coefficients $g_j$ ($j = 0..N$) and $g_f$ of $\varepsilon_k$ for a
    /// current mode whose unit error set is `shape_k` instead of this
    /// mode's: problem (9) of the pair (current, candidate) tightens by
    /// $\varepsilon_k h_{\bar{\mathcal E}_k}(\cdot)$ of the current mode
    /// (eq. 10a, 10b at the newest step, 12). `ls = [L_0, …, L_N]` and
    /// `f_hat` are the mode's, as given to [`Tightening::new`].
    ///
    /// # Errors
    /// [`Error::Shape`] without a terminal set or with `ls` of the wrong
    /// length; those of [`ErrorShape::support`] and
    /// [`ErrorShape::validate`].
    pub fn g_for(
        &self,
        ls: &[Mat<f64>],
        f_hat: MatRef<'_, f64>,
        shape_k: &ErrorShape,
    ) -> Result<(Vec<Col<f64>>, Col<f64>)> {
        shape_k.validate(self.a.nrows())?;
        let term = self.terminal.as_ref().ok_or(Error::Shape {
            what: "terminal set",
            expected: 1,
            found: 0,
        })?;
        if ls.len() != self.stages.len() {
            return Err(Error::Shape {
                what: "L_j count",
                expected: self.stages.len(),
                found: ls.len(),
            });
        }
        let h = self.z.a();
        let mut g = Vec::with_capacity(ls.len());
        g.push(stage0_g(h, f_hat, shape_k)?);
        for l in ls.iter().take(ls.len() - 1) {
            let dirs: Mat<f64> = (l * f_hat).transpose() * h.transpose();
            g.push(supports(shape_k, &(self.a.transpose() * &dirs))?);
        }
        let dirs: Mat<f64> = self.lf_n.transpose() * term.set.a().transpose();
        let g_f = supports(shape_k, &(self.a.transpose() * &dirs))?;
        Ok((g, g_f))
    }
}

/// $\widehat{\mathcal W}(\varepsilon_k, \varepsilon)$ (Section III/VI-A) as a
/// lazy set: $\mathcal W \oplus A\mathcal E(\varepsilon_k) \oplus
/// (-I)\mathcal E(\varepsilon)$, for the error balls of `norm`.
///
/// # Errors
/// [`Error::BadEps`] for a negative or non-finite ε.
pub fn w_hat(
    w: Disturbance,
    a: MatRef<'_, f64>,
    norm: Norm,
    eps_k: f64,
    eps: f64,
) -> Result<polytope::SumOf> {
    let ball = ErrorShape::Ball(norm);
    w_hat_shaped(w, a, (&ball, eps_k), (&ball, eps))
}

/// $\widehat{\mathcal W} = \mathcal W \oplus A\,\varepsilon_k\bar{\mathcal
/// E}_k \oplus (-\varepsilon\bar{\mathcal E})$ for the error sets
/// `(shape_k, eps_k)` of the current mode and `(shape, eps)` of the next
/// (Section III with $\mathcal E(\varepsilon) = \varepsilon\bar{\mathcal E}$).
/// A ball is the [`polytope::Ball`] of [`w_hat`], bit for bit.
///
/// # Errors
/// [`Error::BadEps`] for a negative or non-finite ε;
/// [`Error::BadErrorShape`] for a shape of the wrong dimension.
pub fn w_hat_shaped(
    w: Disturbance,
    a: MatRef<'_, f64>,
    (shape_k, eps_k): (&ErrorShape, f64),
    (shape, eps): (&ErrorShape, f64),
) -> Result<polytope::SumOf> {
    for e in [eps_k, eps] {
        if !(e.is_finite() && e >= 0.0) {
            return Err(Error::BadEps { eps: e });
        }
    }
    let n = a.nrows();
    let minus = Mat::from_fn(n, n, |i, j| if i == j { -1.0 } else { 0.0 });
    let sum = polytope::SumOf::new(n).with(w);
    let sum = match shape_k {
        ErrorShape::Ball(norm) => sum.with(polytope::LinearMap::new(
            a.to_owned(),
            polytope::Ball::centered(*norm, n, eps_k)?,
        )),
        s => sum.with(polytope::LinearMap::new(a.to_owned(), s.scaled(eps_k, n)?)),
    };
    Ok(match shape {
        ErrorShape::Ball(norm) => {
            sum.with(polytope::LinearMap::new(minus, polytope::Ball::centered(*norm, n, eps)?))
        }
        s => sum.with(polytope::LinearMap::new(minus, s.scaled(eps, n)?)),
    })
}

#[cfg(test)]
mod tests;
