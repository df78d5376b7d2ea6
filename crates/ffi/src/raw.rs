//! Raw pointers from C: the one module of the crate with unsafe operations.
//!
//! Every pointer the ABI receives goes through one of these helpers before
//! it is used: they check for null (→ [`RmpcStatus::NullPointer`]),
//! alignment and the length's byte size (→ [`RmpcStatus::BadArgument`],
//! [`RmpcStatus::BadLength`]), and turn the pointer into a reference or a
//! slice whose validity the *caller* of the extern function guarantees (the
//! `# Safety` section of each function states what). Output buffers are
//! seen as `MaybeUninit` (C buffers need not be initialized) and only
//! written. Handles are boxes handed out by [`into_handle`] and taken back
//! by [`free`].

use std::ffi::{CStr, c_char};
use std::mem::MaybeUninit;

use crate::status::{Fail, RmpcStatus};

fn null(what: &str) -> Fail {
    Fail::new(RmpcStatus::NullPointer, format!("`{what}` is a null pointer"))
}

fn check_aligned<T>(p: *const T, what: &str) -> Result<(), Fail> {
    if p.is_aligned() {
        Ok(())
    } else {
        Err(Fail::new(
            RmpcStatus::BadArgument,
            format!("`{what}` is not aligned for its type ({} bytes)", align_of::<T>()),
        ))
    }
}

fn check_len<T>(len: usize, what: &str) -> Result<(), Fail> {
    let size = size_of::<T>().max(1);
    if len > isize::MAX as usize / size {
        Err(Fail::new(RmpcStatus::BadLength, format!("`{what}`: length {len} is too large")))
    } else {
        Ok(())
    }
}

/// `len` elements at `p`, read-only.
///
/// # Safety
/// If `p` is not null it must point to `len` initialized values of `T`
/// that nothing writes to for `'a`.
pub(crate) unsafe fn slice<'a, T>(p: *const T, len: usize, what: &str) -> Result<&'a [T], Fail> {
    if p.is_null() {
        return Err(null(what));
    }
    check_aligned(p, what)?;
    check_len::<T>(len, what)?;
    // SAFETY: `p` is non-null and aligned, `len * size_of::<T>()` fits in an
    // `isize`, and the caller guarantees `len` initialized values behind `p`,
    // not written to for 'a.
    Ok(unsafe { std::slice::from_raw_parts(p, len) })
}

/// `len` elements at `p`, to be written: the memory may be uninitialized
/// (a C buffer the caller has not filled), so the elements are
/// `MaybeUninit` and are only written.
///
/// # Safety
/// If `p` is not null it must be valid for writes of `len` values of `T`
/// that nothing else reads or writes for `'a`.
pub(crate) unsafe fn slice_out<'a, T>(
    p: *mut T,
    len: usize,
    what: &str,
) -> Result<&'a mut [MaybeUninit<T>], Fail> {
    if p.is_null() {
        return Err(null(what));
    }
    check_aligned(p, what)?;
    check_len::<T>(len, what)?;
    // SAFETY: as in `slice`, for writes, with exclusive access for 'a by the
    // caller's guarantee; `MaybeUninit<T>` has the layout of `T` and needs
    // no initialized value.
    Ok(unsafe { std::slice::from_raw_parts_mut(p.cast::<MaybeUninit<T>>(), len) })
}

/// Copies `src` into the start of `dst` (`dst` at least as long).
pub(crate) fn copy_out<T: Copy>(dst: &mut [MaybeUninit<T>], src: &[T]) {
    for (d, s) in dst.iter_mut().zip(src) {
        d.write(*s);
    }
}

/// A single output value at `p`, to be written (the memory may be
/// uninitialized).
///
/// # Safety
/// If `p` is not null it must be valid for writes of a `T` that nothing
/// else reads or writes for `'a`.
pub(crate) unsafe fn out<'a, T>(p: *mut T, what: &str) -> Result<&'a mut MaybeUninit<T>, Fail> {
    if p.is_null() {
        return Err(null(what));
    }
    check_aligned(p, what)?;
    // SAFETY: non-null, aligned, valid for writes and exclusively ours for
    // 'a by the caller's guarantee; `MaybeUninit<T>` has `T`'s layout.
    Ok(unsafe { &mut *p.cast::<MaybeUninit<T>>() })
}

/// The value behind a handle or an input struct.
///
/// # Safety
/// If `p` is not null it must point to a valid `T` (for a handle: one made
/// by [`into_handle`] and not yet freed) that nothing writes to for `'a`.
pub(crate) unsafe fn get<'a, T>(p: *const T, what: &str) -> Result<&'a T, Fail> {
    if p.is_null() {
        return Err(null(what));
    }
    check_aligned(p, what)?;
    // SAFETY: non-null, aligned, and valid and unaliased by writers for 'a
    // by the caller's guarantee.
    Ok(unsafe { &*p })
}

/// The value behind a handle, writable.
///
/// # Safety
/// If `p` is not null it must point to a valid `T` (a handle made by
/// [`into_handle`] and not yet freed) that nothing else uses for `'a`.
pub(crate) unsafe fn get_mut<'a, T>(p: *mut T, what: &str) -> Result<&'a mut T, Fail> {
    if p.is_null() {
        return Err(null(what));
    }
    check_aligned(p, what)?;
    // SAFETY: non-null, aligned, valid and exclusively ours for 'a by the
    // caller's guarantee.
    Ok(unsafe { &mut *p })
}

/// A NUL-terminated string.
///
/// # Safety
/// If `p` is not null it must point to a NUL-terminated string that
/// nothing writes to for `'a`.
pub(crate) unsafe fn c_str<'a>(p: *const c_char, what: &str) -> Result<&'a CStr, Fail> {
    if p.is_null() {
        return Err(null(what));
    }
    // SAFETY: non-null, NUL-terminated and not written to for 'a by the
    // caller's guarantee (`c_char` has alignment 1).
    Ok(unsafe { CStr::from_ptr(p) })
}

/// Writes `value` to the output location `p` (without reading or dropping
/// what was there).
///
/// # Safety
/// If `p` is not null it must be valid for a write of a `T`.
pub(crate) unsafe fn write<T: Copy>(p: *mut T, value: T, what: &str) -> Result<(), Fail> {
    if p.is_null() {
        return Err(null(what));
    }
    check_aligned(p, what)?;
    // SAFETY: non-null, aligned and valid for writes by the caller's
    // guarantee; `T: Copy`, so not dropping the old value leaks nothing.
    unsafe { p.write(value) };
    Ok(())
}

/// A new handle: the box, leaked to C until [`free`].
pub(crate) fn into_handle<T>(value: T) -> *mut T {
    Box::into_raw(Box::new(value))
}

/// Drops a handle made by [`into_handle`]; null does nothing.
///
/// # Safety
/// `p` must be null or a handle made by [`into_handle`] for this `T`, not
/// yet freed and not used afterwards.
pub(crate) unsafe fn free<T>(p: *mut T) {
    if !p.is_null() {
        // SAFETY: `p` came from `Box::into_raw` of a `Box<T>` and is freed
        // once, by the caller's guarantee.
        drop(unsafe { Box::from_raw(p) });
    }
}
