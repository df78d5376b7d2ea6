//! The shape of an estimator mode's error set, $\mathcal E(\varepsilon) =
//! \varepsilon\,\bar{\mathcal E}$.
//!
//! This module owns [`ErrorShape`], the unit set $\bar{\mathcal E}$ of a
//! mode (paper Section III generalized), its support function
//! $h_{\bar{\mathcal E}}$ (Section VI-A: every tightening of eq. 10, 12 and
//! 14 is a sum of support values, so any compact convex $\bar{\mathcal E}$
//! containing the origin keeps Theorems 1 and 2), and [`ScaledShape`], the
//! set $\varepsilon\bar{\mathcal E}$ as a [`Support`] value for
//! $\widehat{\mathcal W}(\varepsilon_k, \varepsilon)$ (eq. 13).
//!
//! The paper's $\mathcal E(\varepsilon) = \{e : \|e\| \le \varepsilon\}$ is
//! [`ErrorShape::Ball`]; a box of radii $r$ per state (a vector ε) is
//! [`ErrorShape::from_radii`], a [`ErrorShape::Box`] scaled by its largest
//! radius; a weighted norm ball and a general polytope are the other two
//! kinds. Because $h_{\varepsilon\bar{\mathcal E}} = \varepsilon
//! h_{\bar{\mathcal E}}$, the tightening stays linear in the scalar ε of
//! eq. (14): only the coefficients $d_j$, $g_j$ change with the shape.

use faer::{Col, ColRef};
use polytope::{Norm, Polytope, Support, SupportError};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, ShapeProblem};

/// The unit error set $\bar{\mathcal E} \subset \mathbb R^n$ of a mode: the
/// estimate of a mode with error bound ε satisfies $x - \hat x \in
/// \varepsilon\bar{\mathcal E}$.
#[derive(Debug, Clone, PartialEq)]
pub enum ErrorShape {
    /// $\{e : \|e\| \le 1\}$, the paper's norm ball (the scalar ε).
    Ball(Norm),
    /// $\{e : |e_s| \le u_s\}$: a box with half-width $u_s \ge 0$ per state.
    Box(Vec<f64>),
    /// $\{e : \|\mathrm{diag}(w)^{-1} e\| \le 1\} = \mathrm{diag}(w)\,\mathcal
    /// B$: the unit ball of `norm` stretched by the weight $w_s > 0$ of each
    /// state (semi-axes $w$ for the 2-norm).
    Weighted {
        /// The norm of the ball $\mathcal B$.
        norm: Norm,
        /// The weights $w_s > 0$, one per state.
        weights: Vec<f64>,
    },
    /// A bounded polytope $\{e : P e \le q\}$ with $q \ge 0$ (it contains the
    /// origin).
    Polytope(Polytope),
}

impl From<Norm> for ErrorShape {
    /// The unit ball of `norm`, the paper's $\mathcal E(1)$.
    fn from(norm: Norm) -> Self {
        ErrorShape::Ball(norm)
    }
}

impl ErrorShape {
    /// The shape of a box of radii `radii` (a vector ε) and the scale ε
    /// with $\varepsilon\bar{\mathcal E} \supseteq \{e : |e_s| \le r_s\}$:
    /// ε is the largest radius and the half-widths $u_s = r_s / \varepsilon$
    /// are rounded up until $\varepsilon u_s \ge r_s$ holds in floating
    /// point, so the tightening never covers less than the box. All radii 0
    /// give ε = 0 and the unit box.
    ///
    /// # Errors
    /// [`Error::BadErrorShape`] for an empty list or a negative or
    /// non-finite radius.
    pub fn from_radii(radii: &[f64]) -> Result<(f64, ErrorShape)> {
        if radii.is_empty() {
            return Err(Error::BadErrorShape(ShapeProblem::Dimension { expected: 1, found: 0 }));
        }
        check_entries(radii, false)?;
        let eps = radii.iter().copied().fold(0.0, f64::max);
        if eps == 0.0 {
            return Ok((0.0, ErrorShape::Box(vec![1.0; radii.len()])));
        }
        let u = radii
            .iter()
            .map(|&r| {
                let mut u = r / eps;
                while eps * u < r {
                    u = u.next_up();
                }
                u
            })
            .collect();
        Ok((eps, ErrorShape::Box(u)))
    }

    /// The number of states the shape is for (`None` for a ball, which has
    /// every dimension).
    pub fn dim(&self) -> Option<usize> {
        match self {
            ErrorShape::Ball(_) => None,
            ErrorShape::Box(u) => Some(u.len()),
            ErrorShape::Weighted { weights, .. } => Some(weights.len()),
            ErrorShape::Polytope(p) => Some(p.dim()),
        }
    }

    /// The norm of a [`ErrorShape::Ball`], the paper's form.
    pub fn ball_norm(&self) -> Option<Norm> {
        match self {
            ErrorShape::Ball(n) => Some(*n),
            _ => None,
        }
    }

    /// Checks the shape for `n` states: the length of its data, radii
    /// finite and $\ge 0$, weights finite and $> 0$, a polytope bounded and
    /// containing the origin.
    ///
    /// # Errors
    /// [`Error::BadErrorShape`] naming the problem.
    pub fn validate(&self, n: usize) -> Result<()> {
        let bad = |p| Err(Error::BadErrorShape(p));
        if let Some(found) = self.dim()
            && found != n
        {
            return bad(ShapeProblem::Dimension { expected: n, found });
        }
        match self {
            ErrorShape::Ball(_) => Ok(()),
            ErrorShape::Box(u) => check_entries(u, false),
            ErrorShape::Weighted { weights, .. } => check_entries(weights, true),
            ErrorShape::Polytope(p) => {
                if let Some(row) = p.b().iter().position(|&b| b < 0.0) {
                    return bad(ShapeProblem::Origin { row, value: p.b()[row] });
                }
                match p.is_bounded(polytope::Tol::DEFAULT) {
                    Ok(true) => Ok(()),
                    _ => bad(ShapeProblem::Unbounded),
                }
            }
        }
    }

    /// $h_{\bar{\mathcal E}}(a) = \max_{e \in \bar{\mathcal E}} a^\top e$:
    /// $\|a\|_*$ for a ball (the dual norm, Section VI-A), $\sum_s |a_s| u_s$
    /// for a box, $\|\mathrm{diag}(w) a\|_*$ for a weighted ball, an LP for
    /// a polytope.
    ///
    /// # Errors
    /// [`Error::Support`] if the LP of a polytope fails.
    ///
    /// # Panics
    /// If `a` has the wrong length (as every [`Support`] set).
    #[track_caller]
    pub fn support(&self, a: ColRef<'_, f64>) -> Result<f64> {
        Ok(self.support_value(a)?)
    }

    /// [`ErrorShape::support`] with the polytope crate's error.
    #[track_caller]
    fn support_value(&self, a: ColRef<'_, f64>) -> std::result::Result<f64, SupportError> {
        if let Some(n) = self.dim() {
            assert_eq!(a.nrows(), n, "error shape: direction has the wrong dimension");
        }
        match self {
            ErrorShape::Ball(norm) => Ok(norm.dual().of(a)),
            ErrorShape::Box(u) => Ok(a.iter().zip(u).map(|(ai, ui)| ai.abs() * ui).sum()),
            ErrorShape::Weighted { norm, weights } => {
                let wa = Col::from_fn(a.nrows(), |s| weights[s] * a[s]);
                Ok(norm.dual().of(wa.as_ref()))
            }
            ErrorShape::Polytope(p) => p.support(a),
        }
    }

    /// The extreme points of a box or polytope shape in $\mathbb R^n$ (the
    /// points where a support value is attained), or `None` for the curved
    /// balls. A polytope's vertices are found by intersecting every
    /// n-subset of its rows, so keep such shapes small.
    ///
    /// # Errors
    /// [`Error::BadErrorShape`] if the shape fails [`ErrorShape::validate`].
    pub fn vertices(&self, n: usize) -> Result<Option<Vec<Col<f64>>>> {
        self.validate(n)?;
        Ok(match self {
            ErrorShape::Ball(Norm::Inf) => Some(box_vertices(&vec![1.0; n])),
            ErrorShape::Ball(Norm::One) => Some(cross_vertices(&vec![1.0; n])),
            ErrorShape::Box(u) => Some(box_vertices(u)),
            ErrorShape::Weighted { norm: Norm::Inf, weights } => Some(box_vertices(weights)),
            ErrorShape::Weighted { norm: Norm::One, weights } => Some(cross_vertices(weights)),
            ErrorShape::Polytope(p) => Some(vertex::enumerate(p)),
            ErrorShape::Ball(Norm::Two) | ErrorShape::Weighted { norm: Norm::Two, .. } => None,
        })
    }

    /// $\varepsilon\bar{\mathcal E}$ in $\mathbb R^n$ as a support-function set.
    ///
    /// # Errors
    /// [`Error::BadEps`] for a negative or non-finite ε;
    /// [`Error::BadErrorShape`] if the shape fails [`ErrorShape::validate`].
    pub fn scaled(&self, eps: f64, n: usize) -> Result<ScaledShape> {
        if !(eps.is_finite() && eps >= 0.0) {
            return Err(Error::BadEps { eps });
        }
        self.validate(n)?;
        Ok(ScaledShape { shape: self.clone(), eps, n })
    }
}

/// Every vertex $(\pm u_1, …, \pm u_n)$ of a box.
fn box_vertices(u: &[f64]) -> Vec<Col<f64>> {
    let n = u.len();
    (0..1usize << n.min(20))
        .map(|bits| Col::from_fn(n, |s| if bits >> s & 1 == 1 { -u[s] } else { u[s] }))
        .collect()
}

/// The $2n$ vertices $\pm w_s e_s$ of a (weighted) 1-norm ball.
fn cross_vertices(w: &[f64]) -> Vec<Col<f64>> {
    let n = w.len();
    (0..2 * n)
        .map(|k| {
            let s = k / 2;
            let v = if k % 2 == 0 { w[s] } else { -w[s] };
            Col::from_fn(n, |i| if i == s { v } else { 0.0 })
        })
        .collect()
}

/// Radii (`positive == false`) or weights (`positive == true`): finite and
/// non-negative, or positive.
fn check_entries(v: &[f64], positive: bool) -> Result<()> {
    let requirement = if positive {
        "a weight must be positive and finite"
    } else {
        "a radius must be non-negative and finite"
    };
    for (index, &value) in v.iter().enumerate() {
        let ok = value.is_finite() && if positive { value > 0.0 } else { value >= 0.0 };
        if !ok {
            return Err(Error::BadErrorShape(ShapeProblem::Entry { index, value, requirement }));
        }
    }
    Ok(())
}

/// The set $\varepsilon\bar{\mathcal E} \subset \mathbb R^n$ of one mode,
/// made by [`ErrorShape::scaled`].
#[derive(Debug, Clone, PartialEq)]
pub struct ScaledShape {
    shape: ErrorShape,
    eps: f64,
    n: usize,
}

impl ScaledShape {
    /// The unit shape $\bar{\mathcal E}$.
    pub fn shape(&self) -> &ErrorShape {
        &self.shape
    }
    /// The scale ε.
    pub fn eps(&self) -> f64 {
        self.eps
    }
}

impl Support for ScaledShape {
    fn dim(&self) -> usize {
        self.n
    }
    #[track_caller]
    fn support(&self, d: ColRef<'_, f64>) -> Result<f64, SupportError> {
        assert_eq!(d.nrows(), self.n, "support direction has the wrong dimension");
        if let Some(index) = d.iter().position(|v| !v.is_finite()) {
            return Err(SupportError::NonFiniteDirection { index });
        }
        Ok(self.eps * self.shape.support_value(d)?)
    }
}

/// The serialized form: the unit balls first, as the three unit variants of
/// [`Norm`] (so that a ball is encoded exactly as the norm it replaced).
#[derive(Serialize, Deserialize)]
enum ShapeDef {
    One,
    Two,
    Inf,
    Box(Vec<f64>),
    Weighted { norm: Norm, weights: Vec<f64> },
    Polytope(Polytope),
}

impl Serialize for ErrorShape {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        let def = match self {
            ErrorShape::Ball(Norm::One) => ShapeDef::One,
            ErrorShape::Ball(Norm::Two) => ShapeDef::Two,
            ErrorShape::Ball(Norm::Inf) => ShapeDef::Inf,
            ErrorShape::Box(u) => ShapeDef::Box(u.clone()),
            ErrorShape::Weighted { norm, weights } => {
                ShapeDef::Weighted { norm: *norm, weights: weights.clone() }
            }
            ErrorShape::Polytope(p) => ShapeDef::Polytope(p.clone()),
        };
        def.serialize(s)
    }
}

impl<'de> Deserialize<'de> for ErrorShape {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let shape = match ShapeDef::deserialize(d)? {
            ShapeDef::One => ErrorShape::Ball(Norm::One),
            ShapeDef::Two => ErrorShape::Ball(Norm::Two),
            ShapeDef::Inf => ErrorShape::Ball(Norm::Inf),
            ShapeDef::Box(u) => ErrorShape::Box(u),
            ShapeDef::Weighted { norm, weights } => ErrorShape::Weighted { norm, weights },
            ShapeDef::Polytope(p) => ErrorShape::Polytope(p),
        };
        let n = shape.dim().unwrap_or(1);
        shape.validate(n).map_err(serde::de::Error::custom)?;
        Ok(shape)
    }
}

mod vertex;

#[cfg(test)]
mod tests;
