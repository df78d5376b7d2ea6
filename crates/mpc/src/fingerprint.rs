//! Byte-level fingerprints of the data a terminal set depends on.
//!
//! This module owns [`Fingerprint`], the stable byte encoding that
//! [`TerminalKey`](crate::TerminalKey) hashes and that every set of
//! [`crate::disturbance`] writes its defining data into.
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
use polytope::{Norm, Polytope};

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

#[cfg(test)]
mod tests;
