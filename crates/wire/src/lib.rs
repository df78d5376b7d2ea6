//! The wire forms shared by the anytime-rmpc crates: `f64` arrays as bytes,
//! and the one fingerprint scheme.
//!
//! This crate owns [`f64s`], the one serde adaptor for a `Vec<f64>` in the
//! workspace: the entries as one byte string of their little-endian
//! IEEE-754 bytes. `polytope` (its `serde_faer` module: matrices,
//! polytopes, sets) and `dualqp` (the solver's set-up) both write their
//! arrays through it, and neither depends on the other, so the few lines
//! live in this leaf instead of twice.
//!
//! Every bit is restored (NaN payloads and signed zeros included), the
//! bytes are the same on every machine (little-endian whatever the CPU),
//! and a binary format such as postcard writes and reads them in one block
//! (a tables file holds millions of entries).
#![doc = include_str!("../README.md")]

/// `#[serde(with = "wire::f64s")]` for a `Vec<f64>`: the entries as one
/// byte string of their little-endian IEEE-754 bytes. Reads a sequence of
/// bytes too (self-describing formats such as JSON); a length that is not a
/// multiple of 8 is a serde error, never a panic.
pub mod f64s {
    use serde::de::{SeqAccess, Visitor};
    use serde::{Deserializer, Serializer};

    /// Serializes `v` as the byte string of its little-endian bytes.
    ///
    /// # Errors
    /// Only the serializer's.
    pub fn serialize<S: Serializer>(v: &[f64], s: S) -> Result<S::Ok, S::Error> {
        let mut bytes = Vec::with_capacity(v.len() * 8);
        for x in v {
            bytes.extend_from_slice(&x.to_le_bytes());
        }
        s.serialize_bytes(&bytes)
    }

    /// Deserializes a byte string whose length is a multiple of 8.
    ///
    /// # Errors
    /// The deserializer's, or a length that is not a multiple of 8.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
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

mod fingerprint;
pub use fingerprint::Fingerprint;

#[cfg(test)]
mod tests;
