//! The tables handle: the offline data, loaded from a tables file.
//!
//! This module owns [`RmpcTables`], an opaque handle on an
//! `Arc<anytime::Tables>` read from the artifact that `rmpc build` writes
//! (from a file, [`rmpc_tables_load_file`], or from bytes in memory,
//! [`rmpc_tables_load_buffer`]; both check everything
//! `anytime::Tables::from_bytes` checks), and its accessors. Tables are
//! immutable: one handle can serve any number of controllers, on any
//! threads, and may be freed before them (each controller keeps the
//! tables alive).

use std::ffi::{CStr, c_char};
use std::sync::Arc;

use anytime::{ArtifactError, Tables};

use crate::last_error::guard;
use crate::raw;
use crate::status::{Fail, RmpcStatus};
use anytime::error_chain;

/// The length of a fingerprint string with its NUL: 64 lower-case hex
/// digits (SHA-256) and the terminator.
pub const RMPC_FINGERPRINT_LEN: usize = 65;

/// Opaque handle on loaded tables (`anytime::Tables`). Made by
/// `rmpc_tables_load_file` or `rmpc_tables_load_buffer`, freed by
/// `rmpc_tables_free`. Immutable: it may be used from several threads at
/// once.
#[derive(Debug)]
pub struct RmpcTables {
    pub(crate) tables: Arc<Tables>,
    /// 64 hex digits and a NUL.
    fingerprint: [u8; RMPC_FINGERPRINT_LEN],
}

impl RmpcTables {
    fn new(tables: Tables) -> Result<Self, Fail> {
        let fp = tables
            .fingerprint()
            .map_err(|e| Fail::new(RmpcStatus::InvalidTables, error_chain(&e)))?;
        let mut fingerprint = [0u8; RMPC_FINGERPRINT_LEN];
        if fp.len() != RMPC_FINGERPRINT_LEN - 1 {
            return Err(Fail::new(RmpcStatus::InvalidTables, "unexpected fingerprint length"));
        }
        fingerprint[..fp.len()].copy_from_slice(fp.as_bytes());
        Ok(RmpcTables { tables: Arc::new(tables), fingerprint })
    }
}

/// One mode of the table: (δ, ε, π) and whether it was excluded offline.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RmpcMode {
    /// Worst-case delay δ from sampling to actuation, in seconds.
    pub delay: f64,
    /// Error bound ε of the estimates: x − x̂ ∈ ε·Ē, the mode's error set
    /// (‖x − x̂‖ ≤ ε in the tables' norm for the paper's ball; for a box of
    /// radii per state, the largest radius).
    pub eps: f64,
    /// Estimation cost π(δ), weighted by α in the mode choice.
    pub penalty: f64,
    /// Whether the mode was excluded offline (one of its sets is empty): it
    /// is never chosen, and a fixed-mode controller cannot run it.
    pub excluded: bool,
}

fn artifact_fail(e: &ArtifactError, prefix: Option<&str>) -> Fail {
    let status = match e {
        ArtifactError::Io { .. } => RmpcStatus::Io,
        ArtifactError::Fingerprint { .. } => RmpcStatus::WrongProblem,
        _ => RmpcStatus::InvalidTables,
    };
    let msg = error_chain(e);
    Fail::new(status, prefix.map_or_else(|| msg.clone(), |p| format!("{p}: {msg}")))
}

/// The expected fingerprint argument: null, or 64 hex digits.
///
/// # Safety
/// `expected` must be null or a NUL-terminated string.
unsafe fn fingerprint_arg<'a>(expected: *const c_char) -> Result<Option<&'a str>, Fail> {
    if expected.is_null() {
        return Ok(None);
    }
    // SAFETY: non-null and NUL-terminated (this function's contract).
    let s = unsafe { raw::c_str(expected, "expected_fingerprint")? };
    match s.to_str() {
        Ok(s)
            if s.len() == RMPC_FINGERPRINT_LEN - 1 && s.bytes().all(|b| b.is_ascii_hexdigit()) =>
        {
            Ok(Some(s))
        }
        _ => Err(Fail::new(
            RmpcStatus::BadArgument,
            format!(
                "`expected_fingerprint` must be {} hex digits (or null), not {:?}",
                RMPC_FINGERPRINT_LEN - 1,
                s.to_string_lossy()
            ),
        )),
    }
}

fn load(bytes: &[u8], expect: Option<&str>, prefix: Option<&str>) -> Result<RmpcTables, Fail> {
    let tables = Tables::from_bytes(bytes, expect).map_err(|e| artifact_fail(&e, prefix))?;
    RmpcTables::new(tables)
}

/// Writes a new handle to `out` (after nulling it, so that `*out` is null
/// whenever the call fails).
///
/// # Safety
/// `out` must be null or valid for a write of a pointer.
unsafe fn load_into(
    out: *mut *mut RmpcTables,
    body: impl FnOnce() -> Result<RmpcTables, Fail>,
) -> Result<(), Fail> {
    // SAFETY: `out` is valid for writes if non-null (this function's contract).
    unsafe { raw::write(out, std::ptr::null_mut(), "out")? };
    let handle = raw::into_handle(body()?);
    // SAFETY: as above.
    unsafe { raw::write(out, handle, "out") }
}

/// Loads the tables file `path` (written by `rmpc build`). With
/// `expected_fingerprint` (64 hex digits, as `rmpc build` prints; null: no
/// check), the tables must have been built for that problem. On success
/// `*out` is a new handle (free it with `rmpc_tables_free`); on failure it
/// is null.
///
/// Returns `RMPC_STATUS_IO` when the file cannot be read,
/// `RMPC_STATUS_INVALID_TABLES` when it is not valid tables (truncated,
/// corrupted, another format version…), `RMPC_STATUS_WRONG_PROBLEM` when the
/// fingerprint differs, `RMPC_STATUS_BAD_ARGUMENT` for a malformed
/// fingerprint or (off Unix) a path that is not UTF-8.
///
/// # Safety
/// `path` must be a NUL-terminated string; `expected_fingerprint` null or a
/// NUL-terminated string; `out` valid for a write of a pointer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rmpc_tables_load_file(
    path: *const c_char,
    expected_fingerprint: *const c_char,
    out: *mut *mut RmpcTables,
) -> RmpcStatus {
    let body = || {
        // SAFETY: NUL-terminated strings or null (contract).
        let (path, expect) =
            unsafe { (raw::c_str(path, "path")?, fingerprint_arg(expected_fingerprint)?) };
        let path = path_of(path)?;
        let shown = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| {
            Fail::new(RmpcStatus::Io, format!("{shown}: cannot read the tables file: {e}"))
        })?;
        load(&bytes, expect, Some(&shown))
    };
    // SAFETY: `out` is valid for a write of a pointer (contract).
    guard(|| unsafe { load_into(out, body) })
}

#[cfg(unix)]
fn path_of(p: &CStr) -> Result<&std::path::Path, Fail> {
    use std::os::unix::ffi::OsStrExt;
    Ok(std::path::Path::new(std::ffi::OsStr::from_bytes(p.to_bytes())))
}

#[cfg(not(unix))]
fn path_of(p: &CStr) -> Result<&std::path::Path, Fail> {
    p.to_str()
        .map(std::path::Path::new)
        .map_err(|_| Fail::new(RmpcStatus::BadArgument, "`path` is not UTF-8"))
}

/// `rmpc_tables_load_file` from the `len` bytes of a tables file at
/// `bytes` (e.g. linked into the program or received over a bus). The
/// bytes are not kept: the caller may free them when the call returns.
///
/// # Safety
/// `bytes` must point to `len` readable bytes; `expected_fingerprint` null
/// or a NUL-terminated string; `out` valid for a write of a pointer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rmpc_tables_load_buffer(
    bytes: *const u8,
    len: usize,
    expected_fingerprint: *const c_char,
    out: *mut *mut RmpcTables,
) -> RmpcStatus {
    let body = || {
        // SAFETY: `len` readable bytes at `bytes`; a NUL-terminated string or
        // null (contract).
        let (bytes, expect) =
            unsafe { (raw::slice(bytes, len, "bytes")?, fingerprint_arg(expected_fingerprint)?) };
        load(bytes, expect, None)
    };
    // SAFETY: `out` is valid for a write of a pointer (contract).
    guard(|| unsafe { load_into(out, body) })
}

/// Frees a tables handle; null does nothing. Controllers made from it stay
/// valid (they share the tables).
///
/// # Safety
/// `tables` must be null or a handle from `rmpc_tables_load_*` not yet
/// freed; it must not be used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rmpc_tables_free(tables: *mut RmpcTables) {
    let _ = guard(|| {
        // SAFETY: null or a live handle, freed once (contract).
        unsafe { raw::free(tables) };
        Ok(())
    });
}

/// The value of `f` on the tables, or `default` for a null handle (or a
/// panic, which cannot happen in these accessors).
///
/// # Safety
/// `tables` must be null or a live handle.
unsafe fn read<T>(tables: *const RmpcTables, default: T, f: impl FnOnce(&Tables) -> T) -> T {
    // SAFETY: null or a live handle (contract).
    match unsafe { raw::get(tables, "tables") } {
        Ok(t) => std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| f(&t.tables)))
            .unwrap_or(default),
        Err(_) => default,
    }
}

/// The state dimension n (the length of an estimate); 0 for a null handle.
///
/// # Safety
/// `tables` must be null or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rmpc_tables_nx(tables: *const RmpcTables) -> usize {
    // SAFETY: null or a live handle (contract).
    unsafe { read(tables, 0, |t| t.config().plant.nx()) }
}

/// The input dimension m (the length of an input); 0 for a null handle.
///
/// # Safety
/// `tables` must be null or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rmpc_tables_nu(tables: *const RmpcTables) -> usize {
    // SAFETY: null or a live handle (contract).
    unsafe { read(tables, 0, |t| t.config().plant.nu()) }
}

/// The number of modes, excluded ones included (the length of a costs
/// buffer); 0 for a null handle.
///
/// # Safety
/// `tables` must be null or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rmpc_tables_n_modes(tables: *const RmpcTables) -> usize {
    // SAFETY: null or a live handle (contract).
    unsafe { read(tables, 0, |t| t.modes().len()) }
}

/// The prediction horizon N; 0 for a null handle.
///
/// # Safety
/// `tables` must be null or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rmpc_tables_horizon(tables: *const RmpcTables) -> usize {
    // SAFETY: null or a live handle (contract).
    unsafe { read(tables, 0, |t| t.config().horizon) }
}

/// The sampling period T in seconds; NaN for a null handle.
///
/// # Safety
/// `tables` must be null or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rmpc_tables_period(tables: *const RmpcTables) -> f64 {
    // SAFETY: null or a live handle (contract).
    unsafe { read(tables, f64::NAN, |t| t.config().period) }
}

/// Mode `index` (0-based) of the table into `*out`.
/// `RMPC_STATUS_BAD_ARGUMENT` if `index` is out of range.
///
/// # Safety
/// `tables` must be null or a live handle; `out` null or valid for a write
/// of an `RmpcMode`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rmpc_tables_mode(
    tables: *const RmpcTables,
    index: usize,
    out: *mut RmpcMode,
) -> RmpcStatus {
    guard(|| {
        // SAFETY: null or a live handle (contract).
        let t = unsafe { raw::get(tables, "tables")? };
        let modes = t.tables.modes();
        let m = modes.get(index).ok_or_else(|| {
            Fail::new(
                RmpcStatus::BadArgument,
                format!(
                    "mode index {index} is out of range: the tables have {} modes",
                    modes.len()
                ),
            )
        })?;
        let mode = RmpcMode {
            delay: m.delay,
            eps: m.eps,
            penalty: m.penalty,
            excluded: t.tables.exclusion(index).is_some(),
        };
        // SAFETY: null or valid for a write of an `RmpcMode` (contract).
        unsafe { raw::write(out, mode, "out") }
    })
}

/// The fingerprint of the problem the tables were built for (64 lower-case
/// hex digits and a NUL, as `rmpc build` prints it) into `buf`, which must
/// hold at least `RMPC_FINGERPRINT_LEN` (65) bytes
/// (`RMPC_STATUS_BAD_LENGTH` otherwise).
///
/// # Safety
/// `tables` must be null or a live handle; `buf` null or valid for writes
/// of `len` bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rmpc_tables_fingerprint(
    tables: *const RmpcTables,
    buf: *mut c_char,
    len: usize,
) -> RmpcStatus {
    guard(|| {
        // SAFETY: null or a live handle; null or `len` writable bytes (contract).
        let (t, out) =
            unsafe { (raw::get(tables, "tables")?, raw::slice_out(buf.cast::<u8>(), len, "buf")?) };
        if len < RMPC_FINGERPRINT_LEN {
            return Err(Fail::new(
                RmpcStatus::BadLength,
                format!("`buf` holds {len} bytes, a fingerprint needs {RMPC_FINGERPRINT_LEN}"),
            ));
        }
        raw::copy_out(out, &t.fingerprint);
        Ok(())
    })
}
