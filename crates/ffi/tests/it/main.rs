//! Tests of the C ABI called from Rust: every check at the boundary (null
//! pointers, lengths, damaged and foreign tables, values out of range) gives
//! its status and a message, the last-error message follows the calls of
//! its thread, a step through the ABI reports what `anytime::Controller`
//! decides, and the handles follow the ownership rules of the docs.
//! The tables are `paper-scaled-cost`'s, built once per test binary.

#[path = "../common/mod.rs"]
mod common;
mod setpoint;

use std::ffi::CStr;
use std::ptr;

use anytime::{Controller, ControllerOptions, Decision, Step};
use anytime_rmpc::*;
use common::{ControllerHandle, TablesHandle, empty_result, last_error};
use faer::Col;

fn bytes() -> &'static [u8] {
    common::tables_bytes()
}

fn loaded() -> TablesHandle {
    TablesHandle::from_bytes(bytes(), None).unwrap()
}

fn options() -> RmpcControllerOptions {
    RmpcControllerOptions { alpha: common::ALPHA, ..rmpc_controller_options_default() }
}

#[track_caller]
fn fails_with(r: Result<impl std::fmt::Debug, common::Failure>, status: RmpcStatus, text: &str) {
    let (s, msg) = r.expect_err("the call succeeded");
    assert_eq!(s, status, "{msg}");
    assert!(msg.contains(text), "message {msg:?} lacks {text:?}");
    assert_eq!(last_error(), msg);
}

#[test]
fn tables_load_and_describe_the_problem() {
    let fp = common::experiment().fingerprint().unwrap();
    let t = TablesHandle::from_bytes(bytes(), Some(&fp)).unwrap();
    assert_eq!(last_error(), "");
    assert_eq!(t.dims(), (4, 2, 3));
    // SAFETY: a live handle.
    let (horizon, period) = unsafe { (rmpc_tables_horizon(t.0), rmpc_tables_period(t.0)) };
    assert_eq!((horizon, period), (50, 0.02));
    let modes = common::tables().modes().to_vec();
    for (i, m) in modes.iter().enumerate() {
        let mut out = RmpcMode { delay: 0.0, eps: 0.0, penalty: 0.0, excluded: true };
        // SAFETY: a live handle and a writable `RmpcMode`.
        assert_eq!(unsafe { rmpc_tables_mode(t.0, i, &mut out) }, RmpcStatus::Ok);
        assert_eq!(
            (out.delay, out.eps, out.penalty, out.excluded),
            (m.delay, m.eps, m.penalty, false)
        );
    }
    let mut out = RmpcMode { delay: 0.0, eps: 0.0, penalty: 0.0, excluded: false };
    // SAFETY: as above.
    let s = unsafe { rmpc_tables_mode(t.0, 3, &mut out) };
    assert_eq!(s, RmpcStatus::BadArgument);
    assert!(last_error().contains("mode index 3 is out of range"), "{}", last_error());
    let mut buf = [0u8; RMPC_FINGERPRINT_LEN];
    // SAFETY: a live handle and `buf.len()` writable bytes.
    let s = unsafe { rmpc_tables_fingerprint(t.0, buf.as_mut_ptr().cast(), buf.len()) };
    assert_eq!(s, RmpcStatus::Ok);
    assert_eq!(CStr::from_bytes_with_nul(&buf).unwrap().to_str().unwrap(), fp);
    // SAFETY: as above, 10 bytes.
    let s = unsafe { rmpc_tables_fingerprint(t.0, buf.as_mut_ptr().cast(), 10) };
    assert_eq!(s, RmpcStatus::BadLength);
    // Upper-case hex is the same fingerprint.
    TablesHandle::from_bytes(bytes(), Some(&fp.to_uppercase())).unwrap();
}

#[test]
fn damaged_and_foreign_tables_are_refused() {
    let b = bytes();
    let mut flipped = b.to_vec();
    let last = flipped.len() - 1;
    flipped[last] ^= 1;
    fails_with(TablesHandle::from_bytes(&flipped, None), RmpcStatus::InvalidTables, "checksum");
    fails_with(
        TablesHandle::from_bytes(&b[..b.len() - 5], None),
        RmpcStatus::InvalidTables,
        "truncated",
    );
    fails_with(TablesHandle::from_bytes(&b[..20], None), RmpcStatus::InvalidTables, "shorter than");
    fails_with(TablesHandle::from_bytes(&[], None), RmpcStatus::InvalidTables, "0 bytes");
    let mut magic = b[..200].to_vec();
    magic[0] = b'X';
    fails_with(
        TablesHandle::from_bytes(&magic, None),
        RmpcStatus::InvalidTables,
        "not an anytime-rmpc tables file",
    );
    let mut version = b.to_vec();
    version[8] = 7;
    fails_with(TablesHandle::from_bytes(&version, None), RmpcStatus::InvalidTables, "version 7");
    // Another problem's fingerprint (the paper's ε), and malformed ones.
    let paper = sim::Scenario::resolve("paper", None).unwrap().prepare().unwrap();
    let other = paper.fingerprint().unwrap();
    fails_with(
        TablesHandle::from_bytes(b, Some(&other)),
        RmpcStatus::WrongProblem,
        "another problem",
    );
    fails_with(TablesHandle::from_bytes(b, Some("abc")), RmpcStatus::BadArgument, "64 hex digits");
    fails_with(TablesHandle::from_bytes(b, Some(&"g".repeat(64))), RmpcStatus::BadArgument, "hex");
}

#[test]
fn files_are_read_and_named_in_errors() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("robot.rmpc");
    std::fs::write(&path, bytes()).unwrap();
    let t = TablesHandle::from_file(&path, None).unwrap();
    assert_eq!(t.dims(), (4, 2, 3));
    fails_with(
        TablesHandle::from_file(&dir.path().join("missing.rmpc"), None),
        RmpcStatus::Io,
        "missing.rmpc",
    );
    std::fs::write(&path, &bytes()[..1000]).unwrap();
    fails_with(
        TablesHandle::from_file(&path, None),
        RmpcStatus::InvalidTables,
        "robot.rmpc: the payload",
    );
}

#[test]
fn null_pointers_are_refused_and_named() {
    let t = loaded();
    let mut out: *mut RmpcTables = ptr::null_mut();
    // SAFETY: every pointer is null or valid; null ones are what is tested.
    unsafe {
        assert_eq!(
            rmpc_tables_load_file(ptr::null(), ptr::null(), &mut out),
            RmpcStatus::NullPointer
        );
        assert!(last_error().contains("`path`"), "{}", last_error());
        assert_eq!(
            rmpc_tables_load_buffer(ptr::null(), 10, ptr::null(), &mut out),
            RmpcStatus::NullPointer
        );
        assert!(last_error().contains("`bytes`"));
        let b = bytes();
        let s = rmpc_tables_load_buffer(b.as_ptr(), b.len(), ptr::null(), ptr::null_mut());
        assert_eq!(s, RmpcStatus::NullPointer);
        assert!(last_error().contains("`out`"));
        let mut c: *mut RmpcController = ptr::null_mut();
        assert_eq!(rmpc_controller_new(ptr::null(), ptr::null(), &mut c), RmpcStatus::NullPointer);
        assert!(c.is_null() && last_error().contains("`tables`"));
        // Null options are the defaults.
        assert_eq!(rmpc_controller_new(t.0, ptr::null(), &mut c), RmpcStatus::Ok);
        let mut ctrl = ControllerHandle(c);
        let (x, mut u, mut costs, mut r) =
            ([30.0, 30.0, 0.0, 0.0], [7.0; 2], [0.0; 3], empty_result());
        let step = |c, x: *const f64, r, u: *mut f64, costs: *mut f64| {
            rmpc_controller_step(c, x, 4, 0.0, r, u, 2, costs, 3)
        };
        let null_x: *const f64 = ptr::null();
        let (xp, up, cp) = (x.as_ptr(), u.as_mut_ptr(), costs.as_mut_ptr());
        let checks = [
            (step(ptr::null_mut(), xp, &mut r, up, cp), last_error(), "`controller`"),
            (step(ctrl.0, null_x, &mut r, up, cp), last_error(), "`x_hat`"),
            (step(ctrl.0, xp, ptr::null_mut(), up, cp), last_error(), "`out`"),
            (step(ctrl.0, xp, &mut r, ptr::null_mut(), cp), last_error(), "`input`"),
        ];
        for (s, msg, name) in checks {
            assert_eq!(s, RmpcStatus::NullPointer);
            assert!(msg.contains(name), "{msg} lacks {name}");
        }
        let s = rmpc_controller_step_missing(
            ctrl.0,
            ptr::null_mut(),
            u.as_mut_ptr(),
            2,
            ptr::null_mut(),
            0,
        );
        assert_eq!(s, RmpcStatus::NullPointer);
        assert_eq!(rmpc_controller_prime(ctrl.0, ptr::null(), 4), RmpcStatus::NullPointer);
        assert_eq!(rmpc_controller_current_mode(ctrl.0, ptr::null_mut()), RmpcStatus::NullPointer);
        assert_eq!(
            rmpc_controller_previous_input(ctrl.0, ptr::null_mut(), 2),
            RmpcStatus::NullPointer
        );
        assert_eq!(rmpc_tables_mode(ptr::null(), 0, ptr::null_mut()), RmpcStatus::NullPointer);
        // Nothing was stepped: the input buffer is untouched. Null costs are allowed.
        assert_eq!(u, [7.0; 2]);
        assert_eq!(
            step(ctrl.0, x.as_ptr(), &mut r, u.as_mut_ptr(), ptr::null_mut()),
            RmpcStatus::Ok
        );
        assert_eq!(ctrl.current_mode(), r.next_mode);
        // Accessors of a null handle, and freeing null.
        assert_eq!((rmpc_tables_nx(ptr::null()), rmpc_tables_n_modes(ptr::null())), (0, 0));
        assert!(rmpc_tables_period(ptr::null()).is_nan());
        rmpc_tables_free(ptr::null_mut());
        rmpc_controller_free(ptr::null_mut());
    }
}

#[test]
fn wrong_lengths_and_values_are_refused() {
    let t = loaded();
    let mut ctrl = ControllerHandle::new(&t, &options()).unwrap();
    let (mut u, mut costs, mut r) = ([7.0; 2], [0.0; 3], empty_result());
    let x = [30.0, 30.0, 0.0, 0.0];
    assert_eq!(ctrl.step(&x[..3], 0.0, &mut r, &mut u, &mut costs), RmpcStatus::BadLength);
    assert!(last_error().contains("`x_hat` has length 3, expected 4"), "{}", last_error());
    assert_eq!(ctrl.step(&x, 0.0, &mut r, &mut u[..1], &mut costs), RmpcStatus::BadLength);
    assert!(last_error().contains("`input` has length 1, expected 2"));
    assert_eq!(ctrl.step(&x, 0.0, &mut r, &mut u, &mut costs[..2]), RmpcStatus::BadLength);
    assert!(last_error().contains("`costs` has length 2, expected 3"));
    assert_eq!(ctrl.step_missing(&mut r, &mut u, &mut [0.0; 4]), RmpcStatus::BadLength);
    fails_with(ctrl.prime(&[1.0; 5]), RmpcStatus::BadLength, "`x_hat`");
    fails_with(ctrl.prime(&[f64::NAN; 4]), RmpcStatus::BadArgument, "NaN");
    fails_with(ctrl.reset(0, Some(&[0.0; 3])), RmpcStatus::BadLength, "`u_prev`");
    fails_with(ctrl.reset(0, Some(&[f64::INFINITY, 0.0])), RmpcStatus::BadArgument, "finite");
    fails_with(ctrl.reset(3, None), RmpcStatus::BadArgument, "cannot be in mode 3");
    assert_eq!(u, [7.0; 2]);
    // A misaligned estimate pointer.
    let raw = [0u8; 64];
    let misaligned = raw.as_ptr().wrapping_add(1).cast::<f64>();
    // SAFETY: the pointer is refused before it is read.
    let s = unsafe {
        rmpc_controller_step(
            ctrl.0,
            misaligned,
            4,
            0.0,
            &mut r,
            u.as_mut_ptr(),
            2,
            ptr::null_mut(),
            0,
        )
    };
    assert_eq!(s, RmpcStatus::BadArgument);
    assert!(last_error().contains("not aligned"));

    // Options.
    let bad = |o: RmpcControllerOptions| ControllerHandle::new(&t, &o);
    let up = [0.0, 1.0, 2.0];
    fails_with(
        bad(RmpcControllerOptions { alpha: -1.0, ..options() }),
        RmpcStatus::BadArgument,
        "alpha = -1",
    );
    fails_with(
        bad(RmpcControllerOptions { alpha: f64::NAN, ..options() }),
        RmpcStatus::BadArgument,
        "alpha",
    );
    fails_with(
        bad(RmpcControllerOptions { initial_mode: 3, ..options() }),
        RmpcStatus::BadArgument,
        "mode index 3 is out of range: the tables have 3 modes",
    );
    fails_with(
        bad(RmpcControllerOptions { fixed_mode: 3, ..options() }),
        RmpcStatus::BadArgument,
        "mode index 3",
    );
    fails_with(
        bad(RmpcControllerOptions { u_prev: up.as_ptr(), u_prev_len: 3, ..options() }),
        RmpcStatus::BadLength,
        "`options.u_prev` has length 3, expected 2",
    );
    let nan = [f64::NAN, 0.0];
    fails_with(
        bad(RmpcControllerOptions { u_prev: nan.as_ptr(), u_prev_len: 2, ..options() }),
        RmpcStatus::BadArgument,
        "u_prev must have 2 finite entries",
    );
    for budget in [1e300, -1.0, f64::NAN] {
        fails_with(
            bad(RmpcControllerOptions { time_budget: budget, ..options() }),
            RmpcStatus::BadArgument,
            "time_budget",
        );
    }
    // A valid u₋₁ and limits.
    let u0 = [1.0, -1.0];
    let o = RmpcControllerOptions {
        u_prev: u0.as_ptr(),
        u_prev_len: 2,
        max_iterations: 100,
        time_budget: 0.5,
        ..options()
    };
    let c = ControllerHandle::new(&t, &o).unwrap();
    let mut got = [0.0; 2];
    // SAFETY: a live handle, 2 writable doubles.
    assert_eq!(unsafe { rmpc_controller_previous_input(c.0, got.as_mut_ptr(), 2) }, RmpcStatus::Ok);
    assert_eq!(got, u0);
}

#[test]
fn last_error_is_per_thread_cleared_on_success_and_truncated_safely() {
    fails_with(TablesHandle::from_bytes(&[1, 2, 3], None), RmpcStatus::InvalidTables, "3 bytes");
    let msg = last_error();
    // Another thread has its own message.
    std::thread::spawn(|| assert_eq!(last_error(), "")).join().unwrap();
    assert_eq!(last_error(), msg);
    // Truncated to the buffer, NUL-terminated; the length of the whole message returned.
    let mut small = [0xffu8; 8];
    // SAFETY: `small` holds 8 writable bytes; null with 0 writes nothing.
    let (n, n0) = unsafe {
        (
            rmpc_last_error(small.as_mut_ptr().cast(), small.len()),
            rmpc_last_error(ptr::null_mut(), 0),
        )
    };
    assert_eq!((n, n0), (msg.len(), msg.len()));
    assert_eq!(&small[..7], &msg.as_bytes()[..7]);
    assert_eq!(small[7], 0);
    // A successful call clears it.
    let _t = loaded();
    assert_eq!(last_error(), "");
}

#[test]
fn status_names_and_versions() {
    let name = |s: i32| {
        // SAFETY: the names are static C strings.
        unsafe { CStr::from_ptr(rmpc_status_name(s)) }.to_str().unwrap().to_owned()
    };
    assert_eq!(name(0), "RMPC_STATUS_OK");
    assert_eq!(name(RmpcStatus::NoneFeasible as i32), "RMPC_STATUS_NONE_FEASIBLE");
    assert_eq!(name(RmpcStatus::Panic as i32), "RMPC_STATUS_PANIC");
    assert_eq!(name(-3), "RMPC_STATUS_UNKNOWN");
    assert_eq!(rmpc_abi_version(), RMPC_ABI_VERSION);
    // SAFETY: a static C string.
    let v = unsafe { CStr::from_ptr(rmpc_version()) }.to_str().unwrap();
    assert_eq!(v, env!("CARGO_PKG_VERSION"));
}

/// 120 steps of the closed loop through the ABI and with the controller
/// directly, side by side: the same inputs, modes, costs and counts.
#[test]
fn a_step_through_the_abi_reports_the_controllers_decision() {
    let tables = common::tables();
    let t = loaded();
    let mut abi = ControllerHandle::new(&t, &options()).unwrap();
    let mut rust =
        Controller::new(tables.clone(), ControllerOptions::default().with_alpha(common::ALPHA))
            .unwrap();
    let x0 = Col::from_fn(4, |i| common::X0[i]);
    abi.prime(&common::X0).unwrap();
    rust.prime(x0.as_ref()).unwrap();
    let modes = tables.modes().to_vec();
    let plants: Vec<common::Plant> =
        modes.iter().map(|m| common::Plant::new(0.02, m.delay)).collect();
    let (mut x, mut u_prev) = (common::X0, [0.0; 2]);
    let mut step = Step::empty();
    let replay = common::replay(5, 120, 0.05, 0.05);
    for (k, r) in replay.iter().enumerate() {
        let mode = rust.current_mode();
        assert_eq!(abi.current_mode() as usize, mode);
        let (mut u, mut costs, mut res) = ([f64::NAN; 2], [0.0; 3], empty_result());
        let status = match r {
            common::Replay::Missing => {
                rust.step_missing_into(&mut step);
                abi.step_missing(&mut res, &mut u, &mut costs)
            }
            common::Replay::OnTime(e) | common::Replay::Late(e) => {
                let x_hat: [f64; 4] = std::array::from_fn(|i| x[i] + modes[mode].eps * e[i]);
                let late = if matches!(r, common::Replay::Late(_)) { 2.0 } else { 0.5 };
                let latency = late * modes[mode].delay;
                rust.step_timed_into(Col::from_fn(4, |i| x_hat[i]).as_ref(), latency, &mut step);
                abi.step(&x_hat, latency, &mut res, &mut u, &mut costs)
            }
        };
        assert_eq!(status, RmpcStatus::Ok, "step {k}: {}", last_error());
        let Decision::Apply { mode: next, input } = &step.decision else { panic!("step {k}") };
        assert_eq!((u[0].to_bits(), u[1].to_bits()), (input[0].to_bits(), input[1].to_bits()));
        assert_eq!((res.current_mode as usize, res.next_mode as usize), (mode, *next));
        assert_eq!(res.fallback, step.fallback);
        assert_eq!(res.modes_solved as usize, step.modes.len());
        let iterations: u32 = step.modes.iter().map(|o| o.iterations).sum();
        assert_eq!(res.qp_iterations, iterations);
        assert_eq!(
            res.modes_feasible as usize,
            step.modes.iter().filter(|o| o.total.is_finite()).count()
        );
        let fault = match step.estimate_fault {
            None => RmpcEstimateFault::None,
            Some(anytime::EstimateFault::Missing) => RmpcEstimateFault::Missing,
            Some(anytime::EstimateFault::Late) => RmpcEstimateFault::Late,
            Some(_) => RmpcEstimateFault::NonFinite,
        };
        assert_eq!(res.estimate_fault, fault, "step {k}");
        assert!(res.elapsed_ns > 0);
        for m in 0..3 {
            match step.modes.iter().find(|o| o.mode == m) {
                Some(o) => assert_eq!(costs[m].to_bits(), o.total.to_bits()),
                None => assert!(costs[m].is_nan(), "step {k} mode {m}: {}", costs[m]),
            }
        }
        x = plants[mode].step(&x, &u_prev, &u);
        u_prev = u;
    }
    assert!(replay.iter().any(|r| matches!(r, common::Replay::Late(_))));
}

#[test]
fn none_feasible_is_a_status_that_leaves_the_input_alone() {
    let t = loaded();
    let mut c = ControllerHandle::new(&t, &options()).unwrap();
    let (mut u, mut costs, mut r) = ([7.0; 2], [0.0; 3], empty_result());
    // No estimate and no plan yet.
    assert_eq!(c.step_missing(&mut r, &mut u, &mut costs), RmpcStatus::NoneFeasible);
    assert!(last_error().contains("no plan to follow"), "{}", last_error());
    assert_eq!(
        (u, r.estimate_fault, r.modes_solved, r.next_mode),
        ([7.0; 2], RmpcEstimateFault::Missing, 0, 0)
    );
    assert!(costs.iter().all(|c| c.is_nan()));
    // An estimate far outside S: every mode's problem is infeasible.
    let far = [1e3, -1e3, 0.0, 0.0];
    assert_eq!(c.step(&far, 0.0, &mut r, &mut u, &mut costs), RmpcStatus::NoneFeasible);
    assert!(last_error().contains("no mode's problem is feasible"));
    assert_eq!((u, r.modes_feasible, r.next_mode, r.fallback), ([7.0; 2], 0, 0, false));
    assert!(r.modes_solved == 3 && costs.iter().all(|c| *c == f64::INFINITY), "{costs:?}");
    // The controller carries on from a feasible estimate.
    assert_eq!(c.step(&common::X0, 0.0, &mut r, &mut u, &mut costs), RmpcStatus::Ok);
    assert_eq!(last_error(), "");
    assert!(u.iter().all(|v| v.is_finite() && *v != 7.0));
}

#[test]
fn fixed_mode_controllers_report_only_their_mode() {
    let t = loaded();
    for m in 0..3 {
        let o = RmpcControllerOptions { fixed_mode: m, initial_mode: 2, ..options() };
        let mut c = ControllerHandle::new(&t, &o).unwrap();
        assert_eq!(c.current_mode(), m as u32);
        let (mut u, mut costs, mut r) = ([0.0; 2], [0.0; 3], empty_result());
        c.prime(&common::X0).unwrap();
        assert_eq!(c.step(&common::X0, 0.0, &mut r, &mut u, &mut costs), RmpcStatus::Ok);
        assert_eq!((r.current_mode, r.next_mode, r.modes_solved), (m as u32, m as u32, 1));
        for (i, cost) in costs.iter().enumerate() {
            assert_eq!(cost.is_finite(), i == m as usize, "mode {i}: {cost}");
        }
        fails_with(
            c.reset((m as u32 + 1) % 3, None),
            RmpcStatus::BadArgument,
            "not the mode of a fixed-mode",
        );
        c.reset(m as u32, None).unwrap();
    }
}

/// A controller keeps its tables alive; one tables handle serves
/// controllers on several threads; a reset restarts the loop.
#[test]
fn handles_follow_the_ownership_rules() {
    struct Shared(*mut RmpcTables);
    // SAFETY: a tables handle is immutable and its tables are `Sync`
    // (the ABI's threading rule, tested here).
    unsafe impl Send for Shared {}
    // SAFETY: as above.
    unsafe impl Sync for Shared {}
    let t = loaded();
    let shared = std::sync::Arc::new(Shared(t.0));
    let runs: Vec<Vec<u64>> = (0..2)
        .map(|_| {
            let shared = shared.clone();
            std::thread::spawn(move || {
                let mut c = ptr::null_mut();
                // SAFETY: the tables handle outlives the threads (joined
                // before `t` is dropped); valid options, a writable out.
                let s = unsafe { rmpc_controller_new(shared.0, &options(), &mut c) };
                assert_eq!(s, RmpcStatus::Ok);
                let mut c = ControllerHandle(c);
                let (mut u, mut r) = ([0.0; 2], empty_result());
                c.prime(&common::X0).unwrap();
                let mut bits = Vec::new();
                for _ in 0..5 {
                    // SAFETY: a live handle, 2 writable doubles, no costs.
                    let s = unsafe {
                        rmpc_controller_step(
                            c.0,
                            common::X0.as_ptr(),
                            4,
                            0.0,
                            &mut r,
                            u.as_mut_ptr(),
                            2,
                            ptr::null_mut(),
                            3,
                        )
                    };
                    assert_eq!(s, RmpcStatus::Ok);
                    bits.extend(u.iter().map(|v| v.to_bits()));
                }
                bits
            })
        })
        .map(|h| h.join().unwrap())
        .collect::<Vec<_>>();
    assert_eq!(runs[0], runs[1]);
    // The tables handle freed first: the controller still steps.
    let mut c = ControllerHandle::new(&t, &options()).unwrap();
    drop(t);
    let (mut u, mut costs, mut r) = ([0.0; 2], [0.0; 3], empty_result());
    assert_eq!(c.step(&common::X0, 0.0, &mut r, &mut u, &mut costs), RmpcStatus::Ok);
    // A reset to mode 2 with a u₋₁.
    c.reset(2, Some(&[0.5, -0.5])).unwrap();
    assert_eq!(c.current_mode(), 2);
    assert_eq!(c.step(&common::X0, 0.0, &mut r, &mut u, &mut costs), RmpcStatus::Ok);
    assert_eq!(r.current_mode, 2);
}
