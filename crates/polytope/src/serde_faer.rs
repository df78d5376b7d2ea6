//! serde forms of faer matrices and of this crate's sets, for artifacts that
//! store offline data bit for bit (e.g. `anytime`'s tables file).
//!
//! This module owns [`MatData`], the serialized form of a dense `f64`
//! matrix (row count, column count, entries in column-major order), and the
//! `#[serde(with = "…")]` adaptors [`mat`], [`col`] and [`mats`] for faer's
//! owned types; a `Vec<f64>` travels through [`wire::f64s`]. faer 0.24 has no serde support
//! of its own. Entries travel as the byte string of their little-endian
//! IEEE-754 bytes, so every bit is restored (NaN payloads included) and a
//! binary format copies them in one block.
//!
//! [`Polytope`] serializes as its rows *as stored* (already normalized: no
//! second normalization on load), and the support-function sets ([`Ball`],
//! [`Hyperrectangle`], [`Point`], [`VPolytope`]) through their checked
//! constructors. Deserialization checks shapes and finiteness and returns a
//! serde error, never a panic, on data that no constructor would accept.
//!
//! # Example
//! ```
//! use faer::mat;
//! use polytope::serde_faer::MatData;
//! let m = mat![[1.0, 2.0], [3.0, 4.0]];
//! let data = MatData::from(m.as_ref());
//! assert_eq!(data.entries, [1.0, 3.0, 2.0, 4.0]);
//! assert_eq!(faer::Mat::try_from(data).unwrap(), m);
//! ```

use faer::{Col, Mat, MatRef};
use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::{Ball, Hyperrectangle, Norm, Point, Polytope, Tol, VPolytope};

/// A dense `f64` matrix as serialized: its shape and its entries in
/// column-major order (as one byte string, [`wire::f64s`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MatData {
    /// Number of rows.
    pub nrows: u64,
    /// Number of columns.
    pub ncols: u64,
    /// `nrows · ncols` entries, column by column.
    #[serde(with = "wire::f64s")]
    pub entries: Vec<f64>,
}

impl From<MatRef<'_, f64>> for MatData {
    fn from(m: MatRef<'_, f64>) -> Self {
        let mut entries = Vec::with_capacity(m.nrows() * m.ncols());
        for j in 0..m.ncols() {
            entries.extend(m.col(j).iter().copied());
        }
        MatData { nrows: m.nrows() as u64, ncols: m.ncols() as u64, entries }
    }
}

/// Why a [`MatData`] is not a matrix.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "a {nrows} × {ncols} matrix needs {expected} entries, found {found} (and each dimension below 2^31)"
)]
pub struct ShapeError {
    /// Declared rows.
    pub nrows: u64,
    /// Declared columns.
    pub ncols: u64,
    /// `nrows · ncols` (`u64::MAX` if that overflows).
    pub expected: u64,
    /// Entries present.
    pub found: u64,
}

impl TryFrom<MatData> for Mat<f64> {
    type Error = ShapeError;
    fn try_from(d: MatData) -> Result<Self, ShapeError> {
        let expected = d.nrows.checked_mul(d.ncols);
        let found = d.entries.len() as u64;
        let err = || ShapeError {
            nrows: d.nrows,
            ncols: d.ncols,
            expected: expected.unwrap_or(u64::MAX),
            found,
        };
        // Each dimension below 2³¹, so that sums and products of dimensions
        // (n + m, nz·(N + 2), …) cannot overflow downstream.
        if expected != Some(found) || d.nrows >= 1 << 31 || d.ncols >= 1 << 31 {
            return Err(err());
        }
        let (Ok(r), Ok(c)) = (usize::try_from(d.nrows), usize::try_from(d.ncols)) else {
            return Err(err());
        };
        Ok(Mat::from_fn(r, c, |i, j| d.entries[j * r + i]))
    }
}

/// `#[serde(with = "polytope::serde_faer::mat")]` for a `Mat<f64>` field.
pub mod mat {
    use super::*;
    /// Serializes `m` as a [`MatData`].
    pub fn serialize<S: Serializer>(m: &Mat<f64>, s: S) -> Result<S::Ok, S::Error> {
        MatData::from(m.as_ref()).serialize(s)
    }
    /// Deserializes a [`MatData`] and checks its shape.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Mat<f64>, D::Error> {
        Mat::try_from(MatData::deserialize(d)?).map_err(D::Error::custom)
    }
}

/// `#[serde(with = "polytope::serde_faer::col")]` for a `Col<f64>` field
/// (its entries as a sequence).
pub mod col {
    use super::*;
    /// Serializes the entries of `v` ([`wire::f64s`]).
    pub fn serialize<S: Serializer>(v: &Col<f64>, s: S) -> Result<S::Ok, S::Error> {
        wire::f64s::serialize(&v.iter().copied().collect::<Vec<f64>>(), s)
    }
    /// Deserializes the entries ([`wire::f64s`]).
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Col<f64>, D::Error> {
        let v = wire::f64s::deserialize(d)?;
        if v.len() >= 1 << 31 {
            return Err(D::Error::custom("a vector of 2^31 entries or more"));
        }
        Ok(Col::from_fn(v.len(), |i| v[i]))
    }
}

/// `#[serde(with = "polytope::serde_faer::mats")]` for a `Vec<Mat<f64>>` field.
pub mod mats {
    use super::*;
    /// Serializes every matrix as a [`MatData`].
    pub fn serialize<S: Serializer>(m: &[Mat<f64>], s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(m.iter().map(|m| MatData::from(m.as_ref())))
    }
    /// Deserializes the matrices and checks their shapes.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Mat<f64>>, D::Error> {
        Vec::<MatData>::deserialize(d)?
            .into_iter()
            .map(|m| Mat::try_from(m).map_err(D::Error::custom))
            .collect()
    }
}

#[derive(Serialize, Deserialize)]
struct PolytopeData {
    a: MatData,
    #[serde(with = "wire::f64s")]
    b: Vec<f64>,
}

impl Serialize for Polytope {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        PolytopeData { a: MatData::from(self.a()), b: self.b().iter().copied().collect() }
            .serialize(s)
    }
}

impl<'de> Deserialize<'de> for Polytope {
    /// The rows as stored; checks the shape, finiteness and non-zero rows
    /// (the rows are not normalized again, so every bit is kept).
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let data = PolytopeData::deserialize(d)?;
        let a = Mat::try_from(data.a).map_err(D::Error::custom)?;
        let b = Col::from_fn(data.b.len(), |i| data.b[i]);
        Polytope::from_stored_rows(a, b).map_err(D::Error::custom)
    }
}

#[derive(Serialize, Deserialize)]
#[serde(remote = "Norm")]
enum NormDef {
    One,
    Two,
    Inf,
}

impl Serialize for Norm {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        NormDef::serialize(self, s)
    }
}

impl<'de> Deserialize<'de> for Norm {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        NormDef::deserialize(d)
    }
}

#[derive(Serialize, Deserialize)]
struct TolData {
    abs: f64,
    rel: f64,
}

impl Serialize for Tol {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        TolData { abs: self.abs, rel: self.rel }.serialize(s)
    }
}

impl<'de> Deserialize<'de> for Tol {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let t = TolData::deserialize(d)?;
        if !(t.abs.is_finite() && t.abs >= 0.0 && t.rel.is_finite() && t.rel >= 0.0) {
            return Err(D::Error::custom(format!(
                "a tolerance must be finite and non-negative, found abs = {}, rel = {}",
                t.abs, t.rel
            )));
        }
        Ok(Tol { abs: t.abs, rel: t.rel })
    }
}

#[derive(Serialize, Deserialize)]
struct BallData {
    norm: Norm,
    #[serde(with = "wire::f64s")]
    center: Vec<f64>,
    radius: f64,
}

impl Serialize for Ball {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let center = self.center().iter().copied().collect();
        BallData { norm: self.norm(), center, radius: self.radius() }.serialize(s)
    }
}

impl<'de> Deserialize<'de> for Ball {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let b = BallData::deserialize(d)?;
        let center = Col::from_fn(b.center.len(), |i| b.center[i]);
        Ball::new(b.norm, center, b.radius).map_err(D::Error::custom)
    }
}

#[derive(Serialize, Deserialize)]
struct BoxData {
    #[serde(with = "wire::f64s")]
    center: Vec<f64>,
    #[serde(with = "wire::f64s")]
    radius: Vec<f64>,
}

impl Serialize for Hyperrectangle {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let center = self.center().iter().copied().collect();
        let radius = self.radius().iter().copied().collect();
        BoxData { center, radius }.serialize(s)
    }
}

impl<'de> Deserialize<'de> for Hyperrectangle {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let b = BoxData::deserialize(d)?;
        let center = Col::from_fn(b.center.len(), |i| b.center[i]);
        let radius = Col::from_fn(b.radius.len(), |i| b.radius[i]);
        Hyperrectangle::new(center, radius).map_err(D::Error::custom)
    }
}

impl Serialize for Point {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        wire::f64s::serialize(&self.coords().iter().copied().collect::<Vec<f64>>(), s)
    }
}

impl<'de> Deserialize<'de> for Point {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let p = wire::f64s::deserialize(d)?;
        Point::new(Col::from_fn(p.len(), |i| p[i])).map_err(D::Error::custom)
    }
}

impl Serialize for VPolytope {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        MatData::from(self.vertices()).serialize(s)
    }
}

impl<'de> Deserialize<'de> for VPolytope {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = Mat::try_from(MatData::deserialize(d)?).map_err(D::Error::custom)?;
        VPolytope::new(v).map_err(D::Error::custom)
    }
}

#[cfg(test)]
mod tests;
