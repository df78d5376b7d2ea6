//! A step through the C ABI allocates nothing: a counting global allocator
//! (a test binary of its own, like `tests/e2e/alloc.rs` of the workspace)
//! watches every `rmpc_controller_step` of two 400-step episodes of the
//! closed loop of `paper-scaled-cost`, from the first step after
//! `rmpc_controller_prime` (Algorithm 1 and every fixed mode, on the
//! tables loaded through the ABI), the
//! `rmpc_controller_reset` between the episodes, and a step that is the
//! first call of the ABI on a new thread (the last-error slot needs no
//! allocation). Steps that follow the shifted plan of eq. (15) (a missing
//! or late estimate) build that plan in new buffers inside `anytime`
//! (issue 21) and are not part of this loop. The counter itself is checked
//! on a failing call, whose message allocates.

#![allow(unsafe_code)]

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use anytime_rmpc::{
    RmpcControllerOptions, RmpcStatus, rmpc_controller_options_default, rmpc_controller_prepare,
};
use common::{ControllerHandle, Replay, TablesHandle, empty_result};

struct Counting;
static COUNT: AtomicUsize = AtomicUsize::new(0);
static ON: AtomicBool = AtomicBool::new(false);

// SAFETY: forwards to the system allocator; counting touches only atomics.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        if ON.load(Ordering::Relaxed) {
            COUNT.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: the caller's contract is `System`'s.
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        // SAFETY: as above.
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        if ON.load(Ordering::Relaxed) {
            COUNT.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: as above.
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations of `f`.
fn counted(f: impl FnOnce() -> RmpcStatus) -> (RmpcStatus, usize) {
    COUNT.store(0, Ordering::Relaxed);
    ON.store(true, Ordering::Relaxed);
    let s = f();
    ON.store(false, Ordering::Relaxed);
    (s, COUNT.load(Ordering::Relaxed))
}

/// Two episodes of the closed loop through the ABI; the allocations of
/// every step after the first and of the reset between the episodes.
fn allocations(t: &TablesHandle, options: &RmpcControllerOptions) -> usize {
    let mut c = ControllerHandle::new(t, options).unwrap();
    let modes: Vec<(f64, f64)> =
        common::tables().modes().iter().map(|m| (m.delay, m.eps)).collect();
    let plants: Vec<common::Plant> = modes.iter().map(|m| common::Plant::new(0.02, m.0)).collect();
    let replay = common::replay(3, common::STEPS, 0.0, 0.0);
    let mut total = 0;
    c.prime(&common::X0).unwrap();
    let initial = c.current_mode();
    for episode in 0..2 {
        if episode > 0 {
            let (s, n) = counted(|| match c.reset(initial, None) {
                Ok(()) => RmpcStatus::Ok,
                Err((s, _)) => s,
            });
            assert_eq!(s, RmpcStatus::Ok);
            total += n;
        }
        let (mut x, mut u_prev, mut mode) = (common::X0, [0.0; 2], initial as usize);
        let (mut u, mut costs, mut r) = ([0.0; 2], vec![0.0; modes.len()], empty_result());
        for (k, e) in replay.iter().enumerate() {
            let Replay::OnTime(e) = e else { unreachable!() };
            let x_hat: [f64; 4] = std::array::from_fn(|i| x[i] + modes[mode].1 * e[i]);
            let (s, n) = counted(|| c.step(&x_hat, modes[mode].0, &mut r, &mut u, &mut costs));
            assert_eq!(s, RmpcStatus::Ok, "episode {episode} step {k}");
            assert!(!r.fallback, "episode {episode} step {k} fell back");
            total += n;
            // The preparation phase allocates nothing either (it solves the
            // problems of the mode in force, once per step).
            for first in [true, false] {
                let mut solved = usize::MAX;
                // SAFETY: a live handle; `solved` is valid for a write.
                let (s, n) = counted(|| unsafe { rmpc_controller_prepare(c.0, &mut solved) });
                assert_eq!(s, RmpcStatus::Ok, "episode {episode} step {k}");
                assert_eq!(solved > 0, first, "episode {episode} step {k}: {solved} solved");
                total += n;
            }
            x = plants[mode].step(&x, &u_prev, &u);
            u_prev = u;
            mode = r.next_mode as usize;
        }
    }
    // The step as the first call of the ABI on another thread (a
    // controller may move between threads).
    struct Moved(ControllerHandle);
    // SAFETY: a controller may be used from another thread, one at a time
    // (the ABI's threading rule); this one is used by the new thread only.
    unsafe impl Send for Moved {}
    let moved = Moved(c);
    let x_hat = common::X0;
    let n = std::thread::spawn(move || {
        let mut moved = moved;
        let (mut u, mut costs, mut r) = ([0.0; 2], vec![0.0; 3], empty_result());
        let (s, n) = counted(|| moved.0.step(&x_hat, 0.0, &mut r, &mut u, &mut costs));
        assert_eq!(s, RmpcStatus::Ok);
        n
    })
    .join()
    .unwrap();
    total + n
}

#[test]
fn steps_through_the_abi_do_not_allocate() {
    // The counter counts: a failing call allocates its message.
    let t = TablesHandle::from_bytes(common::tables_bytes(), None).unwrap();
    let mut c = ControllerHandle::new(&t, &rmpc_controller_options_default()).unwrap();
    let (mut u, mut r) = ([0.0; 2], empty_result());
    let (s, n) = counted(|| c.step(&common::X0[..3], 0.0, &mut r, &mut u, &mut [0.0; 3]));
    assert!(s == RmpcStatus::BadLength && n > 0, "{s:?}, {n} allocations");

    {
        let t = TablesHandle::from_bytes(common::tables_bytes(), None).unwrap();
        let base =
            RmpcControllerOptions { alpha: common::ALPHA, ..rmpc_controller_options_default() };
        for fixed in [-1, 0, 1, 2] {
            let n = allocations(&t, &RmpcControllerOptions { fixed_mode: fixed, ..base });
            assert_eq!(n, 0, "fixed mode {fixed}: {n} allocations");
        }
    }
}
