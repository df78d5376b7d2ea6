//! The one fingerprint scheme of the workspace.
//!
//! This module owns [`Fingerprint`]: SHA-256 over a layout tag (the ASCII
//! name and version of what is fingerprinted, e.g.
//! `anytime-rmpc/tables-problem/v1`) followed by the postcard encoding of
//! each part in order. Postcard writes every float as the little-endian
//! bytes of its bit pattern and every length explicitly, so equal data give
//! equal bytes on every machine and build, and no `Debug`/`Display` output,
//! float formatting or computed value (an LP optimum) enters a digest
//! unless a caller puts it there.

use sha2::{Digest, Sha256};

/// A running fingerprint: a layout tag, then postcard-encoded parts.
///
/// ```
/// let a = wire::Fingerprint::new("example/v1").part(&(1.0_f64, [2_u8, 3])).unwrap().hex();
/// let b = wire::Fingerprint::new("example/v1").part(&(1.0_f64, [2_u8, 3])).unwrap().hex();
/// let c = wire::Fingerprint::new("example/v2").part(&(1.0_f64, [2_u8, 3])).unwrap().hex();
/// assert_eq!(a, b);
/// assert_ne!(a, c);
/// assert_eq!(a.len(), 64);
/// ```
#[derive(Debug, Clone)]
pub struct Fingerprint(Sha256);

impl Fingerprint {
    /// A fingerprint that starts with the bytes of `layout`.
    pub fn new(layout: &str) -> Self {
        let mut h = Sha256::new();
        h.update(layout.as_bytes());
        Fingerprint(h)
    }

    /// Appends the postcard encoding of `part`.
    ///
    /// # Errors
    /// postcard's, for a value it cannot encode (e.g. a map or sequence of
    /// unknown length).
    pub fn part<T: serde::Serialize + ?Sized>(mut self, part: &T) -> Result<Self, postcard::Error> {
        self.0.update(postcard::to_stdvec(part)?);
        Ok(self)
    }

    /// Appends raw bytes (a marker between optional parts).
    pub fn bytes(mut self, bytes: &[u8]) -> Self {
        self.0.update(bytes);
        self
    }

    /// The 32 bytes of the digest.
    pub fn finish(self) -> [u8; 32] {
        self.0.finalize().into()
    }

    /// The digest as 64 lower-case hex digits.
    pub fn hex(self) -> String {
        self.finish().iter().map(|b| format!("{b:02x}")).collect()
    }
}
