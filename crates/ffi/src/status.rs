//! Status codes, the last-error message and the panic guard.
//!
//! This module owns [`RmpcStatus`], what every fallible function of the ABI
//! returns, and the thread-local message that explains it
//! ([`rmpc_last_error`]). Every extern function runs its body through
//! `guard`, which catches any panic (so that none unwinds into C) and
//! records the message: empty after [`RmpcStatus::Ok`], the reason after
//! any other status.

use std::cell::RefCell;
use std::ffi::{CStr, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};

use crate::raw;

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

/// An error and its sources, `": "`-separated.
pub(crate) fn chain(e: &dyn std::error::Error) -> String {
    let mut msg = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        msg.push_str(": ");
        msg.push_str(&c.to_string());
        cause = c.source();
    }
    msg
}

/// The longest message kept, in bytes (longer ones are cut at a character
/// boundary).
const MESSAGE_CAPACITY: usize = 2048;

/// A message in a fixed buffer: the thread-local slot needs no destructor,
/// so that no call (not even the first on a thread) allocates to keep it.
struct Message {
    bytes: [u8; MESSAGE_CAPACITY],
    len: usize,
}

thread_local! {
    /// The message of the last status-returning call on this thread.
    static LAST_ERROR: RefCell<Message> =
        const { RefCell::new(Message { bytes: [0; MESSAGE_CAPACITY], len: 0 }) };
}

/// The longest prefix of `s` of at most `max` bytes that ends at a
/// character boundary.
fn prefix(s: &str, max: usize) -> &str {
    let mut n = s.len().min(max);
    while !s.is_char_boundary(n) {
        n -= 1;
    }
    &s[..n]
}

fn set_last_error(message: &str) {
    LAST_ERROR.with(|m| {
        if let Ok(mut m) = m.try_borrow_mut() {
            let kept = prefix(message, MESSAGE_CAPACITY);
            m.bytes[..kept.len()].copy_from_slice(kept.as_bytes());
            m.len = kept.len();
        }
    });
}

/// Runs the body of an extern function: catches a panic
/// (`RmpcStatus::Panic`, with the panic's message), and records the
/// message of the outcome (cleared on success, which allocates nothing).
pub(crate) fn guard(body: impl FnOnce() -> Result<(), Fail>) -> RmpcStatus {
    match catch_unwind(AssertUnwindSafe(body)) {
        Ok(Ok(())) => {
            set_last_error("");
            RmpcStatus::Ok
        }
        Ok(Err(fail)) => {
            set_last_error(&fail.message);
            fail.status
        }
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .copied()
                .or_else(|| payload.downcast_ref::<String>().map(String::as_str))
                .unwrap_or("(no message)");
            set_last_error(&format!("internal error (a panic was caught): {what}"));
            RmpcStatus::Panic
        }
    }
}

/// Copies the message of the last call on this thread that returned an
/// `RmpcStatus` into `buf` (`len` bytes), NUL-terminated and truncated to
/// `len − 1` bytes if needed (at a UTF-8 character boundary). The message is
/// empty after `RMPC_STATUS_OK`, and is UTF-8 text in English naming what
/// was wrong (the argument, the file, the value). Modes in messages are
/// 0-based indices, as everywhere in the ABI.
///
/// Returns the length of the whole message in bytes, without the NUL (as
/// `snprintf` does): a return value `>= len` means it was truncated. With
/// `buf` null or `len` 0 nothing is written (ask for the length that way).
/// This function does not change the message, and functions that return
/// no status (`rmpc_tables_nx`, `rmpc_version`, …) do not either. The
/// message is per thread: a call on another thread does not change it.
/// Messages longer than 2048 bytes are kept cut (at a character
/// boundary); keeping a message allocates nothing.
///
/// # Safety
/// `buf` must be null or valid for writes of `len` bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rmpc_last_error(buf: *mut c_char, len: usize) -> usize {
    let copy = || {
        LAST_ERROR.with(|m| {
            let Ok(m) = m.try_borrow() else { return 0 };
            // Only whole messages are stored, so the bytes are UTF-8.
            let text = std::str::from_utf8(&m.bytes[..m.len]).unwrap_or("");
            if !buf.is_null() && len > 0 {
                // SAFETY: `buf` is non-null and valid for `len` bytes of
                // writes (this function's contract).
                if let Ok(out) = unsafe { raw::slice_out(buf.cast::<u8>(), len, "buf") } {
                    let kept = prefix(text, len - 1);
                    raw::copy_out(out, kept.as_bytes());
                    out[kept.len()].write(0);
                }
            }
            text.len()
        })
    };
    catch_unwind(copy).unwrap_or(0)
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
