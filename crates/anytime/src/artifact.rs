//! The tables artifact: [`Tables`] as one versioned, checksummed file.
//!
//! This module owns the file format of the tables artifact,
//! [`Tables::to_bytes`] / [`Tables::from_bytes`] (the files themselves are
//! written and read by `sim::TablesFile`: no I/O below `sim`), its
//! [`ArtifactError`]s and the fingerprint of the offline problem
//! ([`problem_fingerprint`]). A deployed controller loads the tables that
//! `rmpc build` wrote instead of recomputing them: every mode's data
//! (eq. 2, 8, 10–14), the condensed QP of every (current, candidate) pair
//! (problem (9)) and the dual active-set set-up of each pair. Only factors
//! are stored: the condensed QP's prediction maps, weights and row normals,
//! and the solver's reversed Cholesky factor, stage basis and normals; no
//! product of them (no constraint matrix, no Gram matrix). Files of another
//! version are refused with [`ArtifactError::Version`]: version 1 held the
//! products; version 2 had a continuous plant only (before
//! [`mpc::PlantModel`]) and a terminal-set key in every mode, where version
//! 3 has an optional one ([`mpc::ModeData::terminal_key`]) under the one
//! fingerprint scheme ([`wire::Fingerprint`]); version 3 had no mixed rows
//! (rate limits, outputs with feedthrough: [`mpc::MixedRows`] in the
//! configuration, their tightening in every mode and their rows in every
//! condensed QP, all present, possibly empty, in version 4) and no
//! set-point (version 4 adds [`Tables::operating_point`] after the pairs).
//!
//! # Format (version 4)
//! All integers little-endian.
//!
//! | bytes | content |
//! |---|---|
//! | 0..8 | magic `RMPCTBL\0` |
//! | 8..12 | format version (`u32`, [`FORMAT_VERSION`]) |
//! | 12..16 | CRC-32 (IEEE) of the payload |
//! | 16..24 | payload length in bytes (`u64`) |
//! | 24..56 | fingerprint of the offline problem (SHA-256, [`problem_fingerprint`]) |
//! | 56.. | payload: the tables in [postcard](https://docs.rs/postcard) 1.x (configuration, modes, mode data, exclusions, pairs, and the optional operating point $(x_s, u_s)$), then, only when a mode has an error shape of its own, the postcard `Vec<Option<ErrorShape>>` of the modes' shapes |
//!
//! The checksum detects damage (every burst of up to 32 flipped bits, all
//! but 2⁻³² of the others) at memory speed (crc32fast); the identity of
//! the problem is the SHA-256 fingerprint. Matrices travel as byte strings
//! of little-endian `f64` (`polytope::serde_faer`).
//!
//! Why postcard: a serde format with a documented, frozen wire
//! specification (1.0), maintained, small, no C code, compact (varint
//! lengths, no field names) and exact for floating point (an `f64` is its 8
//! IEEE-754 bytes), so a loaded controller decides bit for bit as one on
//! built tables. bincode, the other common choice, is no longer maintained;
//! CBOR (ciborium) writes self-describing maps, larger for no gain here.
//!
//! Reading checks, in order: the header's length, the magic, the version,
//! the payload length, the checksum, the decoding (each matrix's shape and
//! finiteness, each set through its checked constructor), the consistency
//! of the decoded tables (every shape the online step indexes with), that
//! the fingerprint in the header is that of the decoded problem, and the
//! fingerprint the caller expects, if any. Each failure is its own
//! [`ArtifactError`]; none panics. As everywhere in the workspace, a
//! message names its own layer only (the file, for [`ArtifactError::Io`]
//! and [`ArtifactError::InFile`]) and the cause is its
//! [`source`](std::error::Error::source): print the chain (`{:#}` with
//! anyhow) to see both.

use std::path::PathBuf;
use std::sync::Arc;

use mpc::{CondensedQp, DualSetup, ModeData, RmpcConfig};
use serde::{Deserialize, Serialize};

use crate::error::Exclusion;
use crate::mode::Mode;
use crate::operating::OperatingPoint;
use crate::tables::{PairTable, Tables, validate_modes};

/// The first 8 bytes of a tables file.
pub const MAGIC: [u8; 8] = *b"RMPCTBL\0";
/// The format version this build writes and reads.
pub const FORMAT_VERSION: u32 = 4;
/// The length of the header, in bytes.
pub const HEADER_LEN: usize = 56;

/// Why a tables artifact could not be written or read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ArtifactError {
    /// Reading or writing the file failed (the I/O error is the source; made
    /// by the crates that do the I/O, e.g. `sim::TablesFile`).
    #[error("{}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A file's content is not valid tables (the file is named; what is
    /// wrong with it is the source; made by the crates that read files).
    #[error("{}", path.display())]
    InFile {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        source: Box<ArtifactError>,
    },
    /// Shorter than the header.
    #[error(
        "{found} bytes, shorter than the {HEADER_LEN}-byte header (truncated, or not a tables file)"
    )]
    TooShort {
        /// The length found.
        found: usize,
    },
    /// The magic is not [`MAGIC`].
    #[error("not an anytime-rmpc tables file: it starts with {found:02x?}, not \"RMPCTBL\\0\"")]
    BadMagic {
        /// The first 8 bytes.
        found: [u8; 8],
    },
    /// A format version this build does not read.
    #[error(
        "tables format version {found}, but this build reads version {supported} only \
         ({}; rebuild the file with `rmpc build`)",
        if *found > *supported { "written by a newer anytime-rmpc" } else { "written by an older anytime-rmpc" }
    )]
    Version {
        /// The version in the file.
        found: u32,
        /// [`FORMAT_VERSION`].
        supported: u32,
    },
    /// The payload is not as long as the header says.
    #[error("the payload is {found} bytes, the header says {expected} (truncated or padded)")]
    Length {
        /// The header's payload length.
        expected: u64,
        /// The bytes after the header.
        found: u64,
    },
    /// The payload's CRC-32 is not the header's.
    #[error(
        "checksum mismatch: the payload's CRC-32 is {found:08x}, the header says {expected:08x} (the file is corrupted)"
    )]
    Checksum {
        /// The header's checksum.
        expected: u32,
        /// The payload's.
        found: u32,
    },
    /// The payload does not decode as tables of this format.
    #[error("the payload does not decode as tables: {0}")]
    Decode(String),
    /// The decoded tables are inconsistent (a shape, an index, a mode).
    #[error("the tables are inconsistent: {0}")]
    Invalid(String),
    /// The tables were built for another offline problem.
    #[error(
        "the tables were built for another problem (scenario): fingerprint {found}, expected {expected}"
    )]
    Fingerprint {
        /// The fingerprint expected by the caller (hex).
        expected: String,
        /// The fingerprint in the file (hex).
        found: String,
    },
    /// The tables cannot be serialized (e.g. a disturbance set of a type of
    /// its own, which has no data form).
    #[error("cannot serialize the tables: {0}")]
    Encode(String),
}

/// The fingerprint of an offline problem, the configuration and the mode
/// table that [`Tables::build`] takes: SHA-256 (lower-case hex) of a layout
/// tag and the postcard encoding of both (every float by its bits). Equal
/// problems give equal fingerprints on every machine.
///
/// # Errors
/// [`ArtifactError::Encode`] for a configuration that cannot be serialized.
pub fn problem_fingerprint(cfg: &RmpcConfig, modes: &[Mode]) -> Result<String, ArtifactError> {
    problem_fingerprint_at(cfg, modes, None)
}

/// [`problem_fingerprint`] of the problem of [`Tables::build_at`]: with a
/// set-point, its $(x_s, u_s)$ enters the fingerprint too (without one, the
/// fingerprint is [`problem_fingerprint`]'s, unchanged).
///
/// # Errors
/// As [`problem_fingerprint`].
pub fn problem_fingerprint_at(
    cfg: &RmpcConfig,
    modes: &[Mode],
    operating: Option<&OperatingPoint>,
) -> Result<String, ArtifactError> {
    Ok(hex(&fingerprint_bytes(cfg, modes, operating)?))
}

fn fingerprint_bytes(
    cfg: &RmpcConfig,
    modes: &[Mode],
    operating: Option<&OperatingPoint>,
) -> Result<[u8; 32], ArtifactError> {
    let enc = |e: postcard::Error| ArtifactError::Encode(e.to_string());
    let mut f = wire::Fingerprint::new("anytime-rmpc/tables-problem/v1")
        .part(cfg)
        .map_err(enc)?
        .part(modes)
        .map_err(enc)?;
    if let Some(shapes) = shape_extension(modes) {
        f = f.bytes(b"error-shapes").part(&shapes).map_err(enc)?;
    }
    if let Some(op) = operating {
        f = f.bytes(b"operating-point").part(op).map_err(enc)?;
    }
    Ok(f.finish())
}

/// The modes' own error shapes, `None` when every mode has the paper's ball
/// (then nothing is appended: such files are byte for byte as before shapes
/// existed).
fn shape_extension(modes: &[Mode]) -> Option<Vec<Option<mpc::ErrorShape>>> {
    modes.iter().any(|m| m.shape.is_some()).then(|| modes.iter().map(|m| m.shape.clone()).collect())
}

fn hex(b: &[u8]) -> String {
    b.iter().map(|b| format!("{b:02x}")).collect()
}

#[derive(Serialize)]
struct TablesRef<'a> {
    cfg: &'a RmpcConfig,
    modes: &'a [Mode],
    data: &'a [Option<ModeData>],
    excluded: &'a [Exclusion],
    pairs: Vec<Vec<PairRef<'a>>>,
    operating: Option<&'a OperatingPoint>,
}

#[derive(Serialize)]
struct PairRef<'a> {
    mode: u64,
    qp: &'a CondensedQp,
    dual: &'a DualSetup,
}

#[derive(Deserialize)]
struct TablesData {
    cfg: RmpcConfig,
    modes: Vec<Mode>,
    data: Vec<Option<ModeData>>,
    excluded: Vec<Exclusion>,
    pairs: Vec<Vec<PairData>>,
    operating: Option<OperatingPoint>,
}

#[derive(Deserialize)]
struct PairData {
    mode: u64,
    qp: CondensedQp,
    dual: DualSetup,
}

impl Tables {
    /// The fingerprint of the problem these tables were built from
    /// ([`problem_fingerprint_at`] of [`Tables::config`], [`Tables::modes`]
    /// and [`Tables::operating_point`]).
    ///
    /// # Errors
    /// [`ArtifactError::Encode`] for a configuration that cannot be serialized.
    pub fn fingerprint(&self) -> Result<String, ArtifactError> {
        problem_fingerprint_at(&self.cfg, &self.modes, self.operating.as_ref())
    }

    /// The tables as the bytes of a tables file (see the [module
    /// docs](crate::artifact) for the format).
    ///
    /// # Errors
    /// [`ArtifactError::Encode`] if a part cannot be serialized (a
    /// disturbance set of a type of its own).
    pub fn to_bytes(&self) -> Result<Vec<u8>, ArtifactError> {
        let view = TablesRef {
            cfg: &self.cfg,
            modes: &self.modes,
            data: &self.data,
            excluded: &self.excluded,
            pairs: self
                .pairs
                .iter()
                .map(|row| {
                    row.iter()
                        .map(|p| PairRef { mode: p.mode as u64, qp: &p.qp, dual: &p.dual })
                        .collect()
                })
                .collect(),
            operating: self.operating.as_ref(),
        };
        let enc = |e: postcard::Error| ArtifactError::Encode(e.to_string());
        let mut payload = postcard::to_stdvec(&view).map_err(enc)?;
        if let Some(shapes) = shape_extension(&self.modes) {
            payload.extend(postcard::to_stdvec(&shapes).map_err(enc)?);
        }
        let fp = fingerprint_bytes(&self.cfg, &self.modes, self.operating.as_ref())?;
        let mut out = Vec::with_capacity(HEADER_LEN + payload.len());
        out.extend_from_slice(&MAGIC);
        out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        out.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
        out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        out.extend_from_slice(&fp);
        out.extend_from_slice(&payload);
        Ok(out)
    }

    /// Reads tables from the bytes of a tables file, checking everything the
    /// [module docs](crate::artifact) list; with `expect`, the fingerprint
    /// (hex) of the problem the caller wants tables for.
    ///
    /// # Errors
    /// One [`ArtifactError`] per kind of damage (never a panic).
    ///
    /// # Example
    /// ```
    /// use anytime::{Mode, Tables, TablesOptions};
    /// use faer::{col, mat, Mat};
    /// use mpc::{ContinuousLti, Feedback, RmpcConfig, TerminalChoice, TerminalOptions};
    /// use polytope::{Norm, Point, Polytope, Tol};
    /// use std::sync::Arc;
    ///
    /// let cfg = RmpcConfig {
    ///     plant: ContinuousLti::new(mat![[0.0]], mat![[1.0]]).unwrap().into(),
    ///     period: 0.1,
    ///     constraints: Polytope::from_bounds(col![-1.0, -1.0].as_ref(), col![1.0, 1.0].as_ref()).unwrap(),
    ///     disturbance: Arc::new(Point::origin(1)),
    ///     error_norm: Norm::Inf,
    ///     q: mat![[1.0]],
    ///     r: mat![[0.1]],
    ///     rate: mat![[0.0]],
    ///     mixed: Default::default(),
    ///     horizon: 5,
    ///     feedback: Feedback::Lqr { q: Mat::identity(2, 2), r: mat![[1.0]] },
    ///     terminal: TerminalOptions { choice: TerminalChoice::MaxRpiLqr, ..Default::default() },
    ///     tol: Tol::DEFAULT,
    /// };
    /// let modes = [Mode::new(0.05, 0.01, 1.0)];
    /// let built = Tables::build(&cfg, &modes, &TablesOptions::default()).unwrap();
    /// let bytes = built.to_bytes().unwrap();
    /// // The deployment checks that the bytes are for the problem it expects.
    /// let expect = anytime::problem_fingerprint(&cfg, &modes).unwrap();
    /// let loaded = Tables::from_bytes(&bytes, Some(&expect)).unwrap();
    /// assert_eq!(loaded.to_bytes().unwrap(), bytes);
    /// // Another problem's fingerprint is refused.
    /// let other = anytime::problem_fingerprint(&cfg, &[Mode::new(0.05, 0.02, 1.0)]).unwrap();
    /// let err = Tables::from_bytes(&bytes, Some(&other)).unwrap_err();
    /// assert!(err.to_string().starts_with("the tables were built for another problem"));
    /// // A truncated file is refused.
    /// assert!(Tables::from_bytes(&bytes[..bytes.len() - 1], None).is_err());
    /// ```
    pub fn from_bytes(bytes: &[u8], expect: Option<&str>) -> Result<Tables, ArtifactError> {
        if bytes.len() < HEADER_LEN {
            return Err(ArtifactError::TooShort { found: bytes.len() });
        }
        let (header, payload) = bytes.split_at(HEADER_LEN);
        let magic: [u8; 8] = header[0..8].try_into().unwrap_or_default();
        if magic != MAGIC {
            return Err(ArtifactError::BadMagic { found: magic });
        }
        let word = |r: std::ops::Range<usize>| {
            let mut b = [0u8; 8];
            b[..r.len()].copy_from_slice(&header[r]);
            u64::from_le_bytes(b)
        };
        let version = word(8..12) as u32;
        if version != FORMAT_VERSION {
            return Err(ArtifactError::Version { found: version, supported: FORMAT_VERSION });
        }
        let expected = word(16..24);
        if expected != payload.len() as u64 {
            return Err(ArtifactError::Length { expected, found: payload.len() as u64 });
        }
        let (stored, sum) = (word(12..16) as u32, crc32fast::hash(payload));
        if sum != stored {
            return Err(ArtifactError::Checksum { expected: stored, found: sum });
        }
        let stored_fp = hex(&header[24..56]);
        if let Some(e) = expect
            && !e.eq_ignore_ascii_case(&stored_fp)
        {
            return Err(ArtifactError::Fingerprint { expected: e.to_string(), found: stored_fp });
        }
        let dec = |e: postcard::Error| ArtifactError::Decode(e.to_string());
        let (mut data, rest): (TablesData, &[u8]) =
            postcard::take_from_bytes(payload).map_err(dec)?;
        if !rest.is_empty() {
            let shapes: Vec<Option<mpc::ErrorShape>> = postcard::from_bytes(rest).map_err(dec)?;
            if shapes.len() != data.modes.len() {
                return Err(ArtifactError::Invalid(format!(
                    "{} error shapes for {} modes",
                    shapes.len(),
                    data.modes.len()
                )));
            }
            for (m, s) in data.modes.iter_mut().zip(shapes) {
                m.shape = s;
            }
        }
        let tables = Tables::from_data(data)?;
        let fp = tables.fingerprint()?;
        if fp != stored_fp {
            return Err(ArtifactError::Invalid(format!(
                "the header's fingerprint {stored_fp} is not that of the tables' problem, {fp}"
            )));
        }
        Ok(tables)
    }

    fn from_data(d: TablesData) -> Result<Tables, ArtifactError> {
        let bad = |what: String| Err(ArtifactError::Invalid(what));
        d.cfg.validate().map_err(|e| ArtifactError::Invalid(format!("configuration: {e}")))?;
        validate_modes(&d.cfg, &d.modes).map_err(|e| ArtifactError::Invalid(e.to_string()))?;
        if let Some(op) = &d.operating {
            op.check(&d.cfg, &d.modes).map_err(|e| ArtifactError::Invalid(e.to_string()))?;
        }
        let n = d.modes.len();
        if d.data.len() != n || d.pairs.len() != n {
            return bad(format!(
                "{n} modes, but {} mode data and {} pair rows",
                d.data.len(),
                d.pairs.len()
            ));
        }
        let (nx, nu, horizon) = (d.cfg.plant.nx(), d.cfg.plant.nu(), d.cfg.horizon);
        for (i, m) in d.data.iter().enumerate() {
            let Some(m) = m else { continue };
            // Modes are numbered from 1 in messages.
            let k = i + 1;
            m.check_shapes().map_err(|e| ArtifactError::Invalid(format!("mode {k}: {e}")))?;
            if *m.shape() != d.modes[i].error_shape(&d.cfg) {
                return bad(format!("mode {k}: its data has another error shape than the mode"));
            }
            if (m.delayed().nx(), m.delayed().nu(), m.horizon()) != (nx, nu, horizon) {
                return bad(format!(
                    "mode {k} has (n, m, N) = ({}, {}, {}), the configuration ({nx}, {nu}, {horizon})",
                    m.delayed().nx(),
                    m.delayed().nu(),
                    m.horizon()
                ));
            }
        }
        for x in &d.excluded {
            if x.mode >= n || d.data[x.mode].is_some() {
                let k = x.mode + 1;
                return bad(format!("exclusion of mode {k} that is not an excluded mode"));
            }
        }
        if d.data.iter().all(Option::is_none) {
            return bad("every mode is excluded".into());
        }
        let surviving: Vec<usize> = (0..n).filter(|&i| d.data[i].is_some()).collect();
        let mut pairs = Vec::with_capacity(n);
        for (c, row) in d.pairs.into_iter().enumerate() {
            let targets: Vec<usize> = row.iter().map(|p| p.mode as usize).collect();
            if targets != surviving {
                return bad(format!(
                    "current mode {c} has pairs for modes {targets:?}, expected {surviving:?}"
                ));
            }
            let mut out = Vec::with_capacity(row.len());
            for p in row {
                let t = p.mode as usize;
                let at = |e: String| ArtifactError::Invalid(format!("pair ({c}, {t}): {e}"));
                p.qp.check_shapes().map_err(|e| at(e.to_string()))?;
                let prob = p.dual.problem();
                let expect = (nu.saturating_mul(horizon.saturating_add(1)), nx, nu, horizon);
                if (p.qp.nvars(), p.qp.nx(), p.qp.nu(), p.qp.horizon()) != expect {
                    return Err(at("the QP's dimensions are not the configuration's".into()));
                }
                if (prob.nvars(), prob.nrows(), prob.nparams())
                    != (p.qp.nvars(), p.qp.nrows(), p.qp.nz().saturating_add(1))
                    || !prob.has_stage_shift()
                {
                    return Err(at("the solver set-up does not match its QP".into()));
                }
                out.push(PairTable { mode: t, qp: p.qp, dual: Arc::new(p.dual) });
            }
            pairs.push(out);
        }
        Ok(Tables {
            cfg: d.cfg,
            modes: d.modes,
            data: d.data,
            excluded: d.excluded,
            pairs,
            operating: d.operating,
        })
    }
}
