//! The error set of a mode as a scenario writes it: `eps` a number (the
//! paper's $\mathcal E(\varepsilon) = \{e : \|e\| \le \varepsilon\}$ in the
//! scenario's `error_norm`) or a list of radii, one per state (a box), and
//! an optional `error` shape scaled by a numeric `eps`,
//! $\mathcal E(\varepsilon) = \varepsilon\bar{\mathcal E}$ (paper Section
//! III, generalized; the tightening of eq. 10–14 uses its support function).
//!
//! This module owns [`EpsSpec`], [`ErrorSpec`], their checks with field
//! paths and their conversion to [`mpc::ErrorShape`].

use faer::{Col, Mat};
use mpc::ErrorShape;
use polytope::Polytope;
use serde::{Deserialize, Serialize};

use super::error::{FieldPath, Reason, ScenarioError, invalid};
use super::spec::ErrorNorm;

type R<T> = Result<T, ScenarioError>;

/// `eps` of a mode: one bound ε for every state, or a radius per state.
#[derive(Debug, Clone, PartialEq)]
pub enum EpsSpec {
    /// `eps = 0.01`: $\|e\| \le \varepsilon$ in the scenario's `error_norm`
    /// (or the scale of the mode's `error` shape).
    Scalar(f64),
    /// `eps = [0.01, 0.2]`: $|e_s| \le r_s$ for each state $s$ (a box).
    Radii(Vec<f64>),
}

impl std::fmt::Display for EpsSpec {
    /// As written in a scenario: `0.01`, or `[0.01, 0.2]` for radii.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EpsSpec::Scalar(e) => write!(f, "{e}"),
            EpsSpec::Radii(r) => {
                let r: Vec<String> = r.iter().map(ToString::to_string).collect();
                write!(f, "[{}]", r.join(", "))
            }
        }
    }
}

impl EpsSpec {
    /// The scalar ε of the mode: the number itself, or the largest radius
    /// (the scale of [`ErrorShape::from_radii`]; NaN if a radius is NaN).
    pub fn scale(&self) -> f64 {
        match self {
            EpsSpec::Scalar(e) => *e,
            EpsSpec::Radii(r) => {
                if r.iter().any(|v| v.is_nan()) {
                    f64::NAN
                } else {
                    r.iter().copied().fold(0.0, f64::max)
                }
            }
        }
    }

    /// Sets the scalar ε to `eps`: a number is replaced, radii are scaled
    /// by `eps / scale` so that the largest is `eps` and the others keep
    /// their ratios (all radii 0 stay 0 unless `eps` is positive, then
    /// they all become `eps`).
    pub fn set_scale(&mut self, eps: f64) {
        match self {
            EpsSpec::Scalar(e) => *e = eps,
            EpsSpec::Radii(r) => {
                let old = r.iter().copied().fold(0.0, f64::max);
                for v in r.iter_mut() {
                    *v = if old > 0.0 { *v * (eps / old) } else { eps };
                }
            }
        }
    }
}

impl From<f64> for EpsSpec {
    fn from(e: f64) -> Self {
        EpsSpec::Scalar(e)
    }
}

impl Serialize for EpsSpec {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            EpsSpec::Scalar(e) => s.serialize_f64(*e),
            EpsSpec::Radii(r) => r.serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for EpsSpec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = EpsSpec;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(
                    "a number (one bound in `error_norm`) or an array of numbers, one radius \
                     per state (e.g. `eps = [0.01, 0.2]`)",
                )
            }
            fn visit_f64<E>(self, v: f64) -> Result<EpsSpec, E> {
                Ok(EpsSpec::Scalar(v))
            }
            fn visit_i64<E>(self, v: i64) -> Result<EpsSpec, E> {
                Ok(EpsSpec::Scalar(v as f64))
            }
            fn visit_u64<E>(self, v: u64) -> Result<EpsSpec, E> {
                Ok(EpsSpec::Scalar(v as f64))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut a: A,
            ) -> Result<EpsSpec, A::Error> {
                let mut r = Vec::new();
                while let Some(v) = a.next_element::<f64>()? {
                    r.push(v);
                }
                Ok(EpsSpec::Radii(r))
            }
        }
        d.deserialize_any(V)
    }
}

/// The unit shape $\bar{\mathcal E}$ of a mode's error set, scaled by its
/// numeric `eps`: `error = { shape = "box", radii = [..] }`,
/// `{ shape = "weighted", norm = "2", weights = [..] }` or
/// `{ shape = "polytope", a = [[..], ..], b = [..] }`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "lowercase", deny_unknown_fields)]
pub enum ErrorSpec {
    /// $\{e : |e_s| \le u_s\}$, half-widths $u_s \ge 0$ per state.
    Box {
        /// The half-widths $u_s$.
        radii: Vec<f64>,
    },
    /// $\{e : \|\mathrm{diag}(w)^{-1}e\| \le 1\}$, weights $w_s > 0$ per state.
    Weighted {
        /// The norm of the ball.
        norm: ErrorNorm,
        /// The weights $w_s$.
        weights: Vec<f64>,
    },
    /// $\{e : a e \le b\}$, bounded, with $b \ge 0$ (it contains the origin).
    Polytope {
        /// The rows, `k × n`.
        a: Vec<Vec<f64>>,
        /// The right-hand sides, `k`.
        b: Vec<f64>,
    },
}

/// Finite entries, non-negative (radii) or positive (weights).
fn check_entries(p: &FieldPath, v: &[f64], n: usize, positive: bool) -> R<()> {
    if v.len() != n {
        return Err(invalid(p.clone(), Reason::PerState { expected: n, found: v.len() }));
    }
    for (i, &x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(invalid(p.at(i), Reason::NonFinite { index: i, value: x }));
        }
        if positive && x <= 0.0 {
            return Err(invalid(p.at(i), Reason::NotPositive { value: x }));
        }
        if x < 0.0 {
            return Err(invalid(
                p.at(i),
                Reason::OutOfRange { value: x, lo: 0.0, hi: f64::INFINITY },
            ));
        }
    }
    Ok(())
}

/// The polytope of an `error = { shape = "polytope", .. }`, checked.
fn polytope_shape(p: &FieldPath, a: &[Vec<f64>], b: &[f64], n: usize) -> R<Polytope> {
    if a.is_empty() {
        return Err(invalid(p.then("a"), Reason::Empty));
    }
    for (i, row) in a.iter().enumerate() {
        if row.len() != n {
            return Err(invalid(
                p.then("a").at(i),
                Reason::PerState { expected: n, found: row.len() },
            ));
        }
        if let Some((j, &v)) = row.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(invalid(p.then("a").at(i), Reason::NonFinite { index: j, value: v }));
        }
        if row.iter().all(|&v| v == 0.0) {
            return Err(invalid(p.then("a"), Reason::ZeroRow { row: i }));
        }
    }
    if b.len() != a.len() {
        return Err(invalid(p.then("b"), Reason::Length { expected: a.len(), found: b.len() }));
    }
    for (i, &v) in b.iter().enumerate() {
        if !v.is_finite() {
            return Err(invalid(p.then("b").at(i), Reason::NonFinite { index: i, value: v }));
        }
        if v < 0.0 {
            return Err(invalid(p.then("b").at(i), Reason::NoOrigin));
        }
    }
    let m = Mat::from_fn(a.len(), n, |i, j| a[i][j]);
    let poly = Polytope::new(m, Col::from_fn(b.len(), |i| b[i]))
        .map_err(|_| invalid(p.clone(), Reason::EmptySet))?;
    match ErrorShape::Polytope(poly.clone()).validate(n) {
        Ok(()) => Ok(poly),
        Err(_) => Err(invalid(p.clone(), Reason::Unbounded)),
    }
}

/// The scalar ε and the unit shape of mode `p` (`modes[i]`) for `n`
/// states, checked with field paths: `None` for the paper's ball of the
/// scenario's `error_norm`.
///
/// # Errors
/// [`ScenarioError::Invalid`] on `modes[i].eps` (a list of the wrong length,
/// a negative or non-finite radius, a list with an `error` shape) or on
/// `modes[i].error` (its own data).
pub(crate) fn mode_error_set(
    p: &FieldPath,
    eps: &EpsSpec,
    error: Option<&ErrorSpec>,
    n: usize,
) -> R<(f64, Option<ErrorShape>)> {
    let shape = match (eps, error) {
        (EpsSpec::Scalar(e), None) => return Ok((*e, None)),
        (EpsSpec::Radii(r), None) => {
            check_entries(&p.then("eps"), r, n, false)?;
            let (eps, shape) =
                ErrorShape::from_radii(r).map_err(|_| invalid(p.then("eps"), Reason::Empty))?;
            return Ok((eps, Some(shape)));
        }
        (EpsSpec::Radii(_), Some(_)) => {
            let hint =
                "a list `eps` is a box already; an `error` shape takes a numeric `eps` (its scale)";
            return Err(invalid(p.then("error"), Reason::NotApplicable { hint }));
        }
        (EpsSpec::Scalar(_), Some(spec)) => spec,
    };
    let q = p.then("error");
    let shape = match shape {
        ErrorSpec::Box { radii } => {
            check_entries(&q.then("radii"), radii, n, false)?;
            ErrorShape::Box(radii.clone())
        }
        ErrorSpec::Weighted { norm, weights } => {
            check_entries(&q.then("weights"), weights, n, true)?;
            ErrorShape::Weighted { norm: norm.norm(), weights: weights.clone() }
        }
        ErrorSpec::Polytope { a, b } => ErrorShape::Polytope(polytope_shape(&q, a, b, n)?),
    };
    Ok((eps.scale(), Some(shape)))
}

#[cfg(test)]
mod tests;
