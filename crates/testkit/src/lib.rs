//! Test-only helpers shared by the tests, benchmarks and examples of the
//! workspace (`publish = false`): the case-study model in closed form
//! ([`case_study`]), reference algorithms that are deliberately naive and
//! independent of the library's own ([`reference`](mod@reference)), and a small seeded
//! random-number generator ([`Lcg`]).
//!
//! Nothing here is used by library code: a helper that a library needs
//! belongs in that library.
//!
//! # Example
//! ```
//! use testkit::{Lcg, case_study, reference};
//! let (a, b) = case_study::expanded(0.02, 0.005);
//! assert_eq!((a.nrows(), b.ncols()), (6, 2));
//! let q = faer::Mat::<f64>::identity(6, 6);
//! let r = faer::Mat::<f64>::identity(2, 2);
//! let k = reference::dlqr(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref());
//! assert_eq!((k.nrows(), k.ncols()), (2, 6));
//! let mut rng = Lcg::new(7);
//! assert!((-1.0..1.0).contains(&rng.next_f64()));
//! ```

#![deny(missing_docs)]

pub mod case_study;
pub mod reference;

/// A 64-bit linear congruential generator (Knuth's MMIX constants) with
/// uniform draws in $[-1, 1)$: tiny, seeded, and identical on every
/// platform, for test data only.
#[derive(Debug, Clone)]
pub struct Lcg(pub u64);

impl Lcg {
    /// A generator with state `seed`.
    pub fn new(seed: u64) -> Self {
        Lcg(seed)
    }

    /// The next draw, uniform in $[-1, 1)$ (53 random bits).
    pub fn next_f64(&mut self) -> f64 {
        self.0 =
            self.0.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        ((self.0 >> 11) as f64) / ((1u64 << 53) as f64) * 2.0 - 1.0
    }

    /// A draw uniform in $[lo, hi)$.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * 0.5 * (self.next_f64() + 1.0)
    }

    /// An `nrows × ncols` matrix of draws in $[-1, 1)$, column by column.
    pub fn mat(&mut self, nrows: usize, ncols: usize) -> faer::Mat<f64> {
        let mut m = faer::Mat::zeros(nrows, ncols);
        for j in 0..ncols {
            for i in 0..nrows {
                m[(i, j)] = self.next_f64();
            }
        }
        m
    }
}

/// The C header cbindgen generates for the crate in `crate_dir` with its
/// `cbindgen.toml` (the ABI's `include/anytime_rmpc.h`, checked by the
/// `header` test of `anytime-rmpc-ffi`).
///
/// # Errors
/// The configuration file cannot be read, or cbindgen cannot parse the
/// crate (the message says which).
pub fn c_header(crate_dir: &std::path::Path) -> Result<String, String> {
    let config_path = crate_dir.join("cbindgen.toml");
    let config = cbindgen::Config::from_file(&config_path)
        .map_err(|e| format!("{}: {e}", config_path.display()))?;
    let mut out = Vec::new();
    cbindgen::Builder::new()
        .with_crate(crate_dir)
        .with_config(config)
        .generate()
        .map_err(|e| format!("cbindgen on {}: {e}", crate_dir.display()))?
        .write(&mut out);
    String::from_utf8(out).map_err(|e| format!("the header is not UTF-8: {e}"))
}
