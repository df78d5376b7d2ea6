//! The last-error message and the panic guard.
//!
//! This module owns the thread-local message that explains the status of
//! the last call ([`rmpc_last_error`]) and `guard`, through which every
//! extern function runs its body: it catches any panic (so that none unwinds
//! into C) and records the message, empty after
//! [`RmpcStatus::Ok`], the reason after any other
//! status.

use std::cell::RefCell;
use std::ffi::c_char;
use std::panic::{AssertUnwindSafe, catch_unwind};

use crate::raw;
use crate::status::{Fail, RmpcStatus};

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

#[cfg(test)]
mod tests;
