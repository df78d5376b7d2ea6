//! Status codes and versions.
//!
//! This module owns [`RmpcStatus`], what every fallible function of the ABI
//! returns, with its names ([`rmpc_status_name`]), the failure value `Fail`
//! that the extern functions build before it becomes a status and a message
//! (see [`crate::last_error`]), and the ABI and library versions.

use std::ffi::{CStr, c_char};

/// What a function of the ABI returns. `RMPC_STATUS_OK` (0) is success;
/// every other value comes with a message (`rmpc_last_error`). The values
/// are part of the ABI and never change meaning; new ones may be added.
#[repr(i32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RmpcStatus {
    /// Success.
    Ok = 0,
    /// A required pointer argument is null.
    NullPointer = 1,
    /// A buffer's length is not the one required (e.g. `nx` is not the
    /// tables' state dimension), or too small for a string.
    BadLength = 2,
    /// A value is out of range: a mode index, α, a non-finite input, a
    /// string that is not UTF-8 or not a fingerprint, a misaligned pointer.
    BadArgument = 3,
    /// Reading a file failed.
    Io = 4,
    /// The bytes are not valid tables: not a tables file, truncated,
    /// corrupted (checksum), another format version, inconsistent content.
    InvalidTables = 5,
    /// The tables are valid but were built for another problem than the
    /// fingerprint the caller expects.
    WrongProblem = 6,
    /// A fixed-mode controller was asked for a mode excluded offline (one
    /// of its sets is empty, see `rmpc sets`).
    ModeExcluded = 7,
    /// The QP solver of a mode pair could not be set up.
    SolverSetup = 8,
    /// A step found no feasible mode and produced no input (Algorithm 1's
    /// `NoneFeasible`; or a step without an estimate and without a plan to
    /// follow). Not a failure of the call: the step result and the costs
    /// are written, the input buffer is left as it was, and the controller
    /// keeps its mode and previous input. By Theorem 2 this does not happen
    /// after a feasible step unless the error or disturbance bounds were
    /// violated.
    NoneFeasible = 9,
    /// A panic inside the library was caught (a bug; please report it with
    /// the message). A controller that returned it is poisoned: every
    /// later call on it returns `RMPC_STATUS_PANIC`; free it.
    Panic = 10,
}

impl RmpcStatus {
    /// The status's name, as in the header (`"RMPC_STATUS_OK"`, …).
    pub fn name(self) -> &'static CStr {
        match self {
            RmpcStatus::Ok => c"RMPC_STATUS_OK",
            RmpcStatus::NullPointer => c"RMPC_STATUS_NULL_POINTER",
            RmpcStatus::BadLength => c"RMPC_STATUS_BAD_LENGTH",
            RmpcStatus::BadArgument => c"RMPC_STATUS_BAD_ARGUMENT",
            RmpcStatus::Io => c"RMPC_STATUS_IO",
            RmpcStatus::InvalidTables => c"RMPC_STATUS_INVALID_TABLES",
            RmpcStatus::WrongProblem => c"RMPC_STATUS_WRONG_PROBLEM",
            RmpcStatus::ModeExcluded => c"RMPC_STATUS_MODE_EXCLUDED",
            RmpcStatus::SolverSetup => c"RMPC_STATUS_SOLVER_SETUP",
            RmpcStatus::NoneFeasible => c"RMPC_STATUS_NONE_FEASIBLE",
            RmpcStatus::Panic => c"RMPC_STATUS_PANIC",
        }
    }
}

/// A failed call: its status and the message for `rmpc_last_error`.
#[derive(Debug)]
pub(crate) struct Fail {
    pub(crate) status: RmpcStatus,
    pub(crate) message: String,
}

impl Fail {
    pub(crate) fn new(status: RmpcStatus, message: impl Into<String>) -> Self {
        Fail { status, message: message.into() }
    }
}

/// The name of a status code as a static NUL-terminated string
/// (`"RMPC_STATUS_NONE_FEASIBLE"`); `"RMPC_STATUS_UNKNOWN"` for a value that
/// is not a status of this version.
#[unsafe(no_mangle)]
pub extern "C" fn rmpc_status_name(status: i32) -> *const c_char {
    const ALL: [RmpcStatus; 11] = [
        RmpcStatus::Ok,
        RmpcStatus::NullPointer,
        RmpcStatus::BadLength,
        RmpcStatus::BadArgument,
        RmpcStatus::Io,
        RmpcStatus::InvalidTables,
        RmpcStatus::WrongProblem,
        RmpcStatus::ModeExcluded,
        RmpcStatus::SolverSetup,
        RmpcStatus::NoneFeasible,
        RmpcStatus::Panic,
    ];
    ALL.iter().find(|s| **s as i32 == status).map_or(c"RMPC_STATUS_UNKNOWN", |s| s.name()).as_ptr()
}

/// The version of the ABI this header describes. A program checks that the
/// library it runs with has the same: `rmpc_abi_version() == RMPC_ABI_VERSION`.
/// It changes when a function, a struct or a meaning changes incompatibly.
pub const RMPC_ABI_VERSION: u32 = 1;

/// The `RMPC_ABI_VERSION` of the library (not of the header the caller
/// was compiled with).
#[unsafe(no_mangle)]
pub extern "C" fn rmpc_abi_version() -> u32 {
    RMPC_ABI_VERSION
}

const VERSION: &CStr =
    match CStr::from_bytes_with_nul(concat!(env!("CARGO_PKG_VERSION"), "\0").as_bytes()) {
        Ok(v) => v,
        Err(_) => panic!("the package version has a NUL byte"),
    };

/// The version of the library (the `anytime-rmpc-ffi` crate, e.g.
/// `"0.1.0"`), a static NUL-terminated string.
#[unsafe(no_mangle)]
pub extern "C" fn rmpc_version() -> *const c_char {
    VERSION.as_ptr()
}

#[cfg(test)]
mod tests;
