//! Byte-level fingerprints of the data a terminal set depends on.
//!
//! This module owns [`Fingerprint`], the stable byte encoding that
//! [`TerminalKey`](crate::TerminalKey) hashes, and [`DisturbanceSet`], the
//! disturbance type of [`RmpcConfig`](crate::RmpcConfig): a support-function
//! set that can also describe itself by its defining data.
//!
//! # Encoding (version 2)
//! A fingerprint is a sequence of fields. Every field starts with an ASCII
//! tag and its length in bytes as a little-endian `u64`; a matrix is its
//! `u64` row and column counts followed by its entries in column-major
//! order as the little-endian bytes of their IEEE-754 bit patterns. No
//! `Debug` or `Display` output, no floating-point formatting and no
//! computed value (e.g. an LP optimum) enters it, so equal data gives equal
//! bytes on every machine and every build, and different data gives
//! different bytes.

use faer::{ColRef, MatRef};
use polytope::{Ball, Hyperrectangle, Norm, Point, Polytope, Support, VPolytope};

/// An append-only buffer of fingerprint fields.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Fingerprint(Vec<u8>);

impl Fingerprint {
    /// An empty fingerprint.
    pub fn new() -> Self {
        Self::default()
    }

    /// The SHA-256 digest of the encoded bytes, as lower-case hex: the one
    /// fingerprint of the workspace (terminal-set keys, campaign manifests).
    pub fn sha256(&self) -> String {
        use sha2::{Digest, Sha256};
        Sha256::digest(&self.0).iter().map(|b| format!("{b:02x}")).collect()
    }

    /// The encoded bytes.
    pub fn as_bytes(&self) -> &[u8] {
        &self.0
    }

    fn field(&mut self, tag: &str, body: impl FnOnce(&mut Vec<u8>)) {
        let mut b = Vec::new();
        body(&mut b);
        self.0.extend_from_slice(tag.as_bytes());
        self.0.extend_from_slice(&(b.len() as u64).to_le_bytes());
        self.0.extend_from_slice(&b);
    }

    /// Appends raw bytes under `tag`.
    pub fn bytes(&mut self, tag: &str, bytes: &[u8]) {
        self.field(tag, |b| b.extend_from_slice(bytes));
    }

    /// Appends an unsigned integer under `tag`.
    pub fn u64(&mut self, tag: &str, v: u64) {
        self.bytes(tag, &v.to_le_bytes());
    }

    /// Appends a float (its bit pattern) under `tag`.
    pub fn f64(&mut self, tag: &str, v: f64) {
        self.bytes(tag, &v.to_bits().to_le_bytes());
    }

    /// Appends a matrix under `tag`.
    pub fn mat(&mut self, tag: &str, m: MatRef<'_, f64>) {
        self.field(tag, |b| {
            b.extend_from_slice(&(m.nrows() as u64).to_le_bytes());
            b.extend_from_slice(&(m.ncols() as u64).to_le_bytes());
            for j in 0..m.ncols() {
                for i in 0..m.nrows() {
                    b.extend_from_slice(&m[(i, j)].to_bits().to_le_bytes());
                }
            }
        });
    }

    /// Appends a vector under `tag` (as an `n × 1` matrix).
    pub fn col(&mut self, tag: &str, v: ColRef<'_, f64>) {
        self.mat(tag, v.as_mat());
    }

    /// Appends a norm under `tag`.
    pub fn norm(&mut self, tag: &str, n: Norm) {
        let code: u8 = match n {
            Norm::One => 1,
            Norm::Two => 2,
            Norm::Inf => 0xff,
        };
        self.bytes(tag, &[code]);
    }

    /// Appends a polytope under `tag`.
    pub fn polytope(&mut self, tag: &str, p: &Polytope) {
        let mut inner = Fingerprint::new();
        inner.mat("A", p.a());
        inner.col("b", p.b());
        self.bytes(tag, inner.as_bytes());
    }
}

/// A disturbance set: a support-function set that can describe itself by
/// its defining data, so that terminal sets built from it can be cached
/// under a key that depends on that data only.
///
/// Implemented for the sets of `polytope` and for
/// [`SampledDisturbance`](crate::SampledDisturbance). A set of your own
/// implements [`Support`] and writes its data with the methods of
/// [`Fingerprint`], starting with a tag that names the type.
pub trait DisturbanceSet: Support + Send + Sync {
    /// Appends the set's defining data.
    fn fingerprint(&self, out: &mut Fingerprint);

    /// The set as serializable data, for artifacts that store a
    /// configuration (`None`, the default, for a set of your own: saving
    /// such a configuration is then an error that says so).
    fn to_data(&self) -> Option<DisturbanceData> {
        None
    }
}

/// A disturbance set as serialized data: the sets of `polytope` and
/// [`SampledDisturbance`](crate::SampledDisturbance), each rebuilt on load
/// through its checked constructor.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub enum DisturbanceData {
    /// A [`Point`] (e.g. $\{0\}$).
    Point(Point),
    /// A [`Ball`].
    Ball(Ball),
    /// A [`Hyperrectangle`].
    Box(Hyperrectangle),
    /// A [`VPolytope`].
    VPolytope(VPolytope),
    /// A [`Polytope`].
    Polytope(Polytope),
    /// A [`SampledDisturbance`](crate::SampledDisturbance).
    Sampled(Box<crate::SampledDisturbance>),
}

impl DisturbanceData {
    /// The set, as the disturbance type of [`RmpcConfig`](crate::RmpcConfig).
    pub fn into_set(self) -> crate::Disturbance {
        match self {
            DisturbanceData::Point(p) => std::sync::Arc::new(p),
            DisturbanceData::Ball(b) => std::sync::Arc::new(b),
            DisturbanceData::Box(b) => std::sync::Arc::new(b),
            DisturbanceData::VPolytope(v) => std::sync::Arc::new(v),
            DisturbanceData::Polytope(p) => std::sync::Arc::new(p),
            DisturbanceData::Sampled(s) => std::sync::Arc::new(*s),
        }
    }
}

/// `#[serde(with)]` for a [`Disturbance`](crate::Disturbance) field: the set
/// as its [`DisturbanceData`].
pub(crate) mod disturbance_serde {
    use serde::{Deserialize, Serialize};

    pub(crate) fn serialize<S: serde::Serializer>(
        w: &crate::Disturbance,
        s: S,
    ) -> Result<S::Ok, S::Error> {
        use serde::ser::Error as _;
        match w.to_data() {
            Some(d) => d.serialize(s),
            None => Err(S::Error::custom(
                "the disturbance set is of a type of its own, which has no serializable form \
                 (DisturbanceSet::to_data returns None)",
            )),
        }
    }

    pub(crate) fn deserialize<'de, D: serde::Deserializer<'de>>(
        d: D,
    ) -> Result<crate::Disturbance, D::Error> {
        Ok(super::DisturbanceData::deserialize(d)?.into_set())
    }
}

impl DisturbanceSet for Point {
    fn to_data(&self) -> Option<DisturbanceData> {
        Some(DisturbanceData::Point(self.clone()))
    }
    fn fingerprint(&self, out: &mut Fingerprint) {
        out.col("Point", self.coords());
    }
}

impl DisturbanceSet for Ball {
    fn to_data(&self) -> Option<DisturbanceData> {
        Some(DisturbanceData::Ball(self.clone()))
    }
    fn fingerprint(&self, out: &mut Fingerprint) {
        out.norm("Ball.norm", self.norm());
        out.col("Ball.center", self.center());
        out.f64("Ball.radius", self.radius());
    }
}

impl DisturbanceSet for Hyperrectangle {
    fn to_data(&self) -> Option<DisturbanceData> {
        Some(DisturbanceData::Box(self.clone()))
    }
    fn fingerprint(&self, out: &mut Fingerprint) {
        out.col("Box.center", self.center());
        out.col("Box.radius", self.radius());
    }
}

impl DisturbanceSet for VPolytope {
    fn to_data(&self) -> Option<DisturbanceData> {
        Some(DisturbanceData::VPolytope(self.clone()))
    }
    fn fingerprint(&self, out: &mut Fingerprint) {
        out.mat("VPolytope", self.vertices());
    }
}

impl DisturbanceSet for Polytope {
    fn to_data(&self) -> Option<DisturbanceData> {
        Some(DisturbanceData::Polytope(self.clone()))
    }
    fn fingerprint(&self, out: &mut Fingerprint) {
        out.polytope("Polytope", self);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::col;

    fn fp(w: &dyn DisturbanceSet) -> Vec<u8> {
        let mut f = Fingerprint::new();
        w.fingerprint(&mut f);
        f.0
    }

    #[test]
    fn equal_data_equal_bytes_different_data_different_bytes() {
        let a = Hyperrectangle::from_bounds(col![-1.0, -2.0].as_ref(), col![1.0, 2.0].as_ref())
            .unwrap();
        let b = Hyperrectangle::from_bounds(col![-1.0, -2.0].as_ref(), col![1.0, 2.0].as_ref())
            .unwrap();
        assert_eq!(fp(&a), fp(&b));
        // Same support on every axis direction, different set.
        let c = Ball::centered(Norm::Inf, 2, 1.0).unwrap();
        let d = Ball::centered(Norm::Two, 2, 1.0).unwrap();
        assert_ne!(fp(&c), fp(&d));
        // The box [-1, 1]² and the ∞-ball of radius 1 are the same set but
        // different data: a cache miss at worst, never a wrong hit.
        let e = Hyperrectangle::from_bounds(col![-1.0, -1.0].as_ref(), col![1.0, 1.0].as_ref())
            .unwrap();
        assert_ne!(fp(&c), fp(&e));
        // −0.0 and 0.0 are different bits: no silent merge through formatting.
        assert_ne!(fp(&Point::new(col![0.0]).unwrap()), fp(&Point::new(col![-0.0]).unwrap()));
    }

    #[test]
    fn fields_are_length_prefixed() {
        let mut f = Fingerprint::new();
        f.bytes("ab", b"c");
        let mut g = Fingerprint::new();
        g.bytes("a", b"bc");
        assert_ne!(f, g);
        assert_eq!(f.as_bytes(), b"ab\x01\0\0\0\0\0\0\0c");
    }
}
