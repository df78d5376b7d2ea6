//! Helpers shared by the test binaries and the bench of `anytime-rmpc-ffi`:
//! the case study's tables (built once per binary), a small safe wrapper
//! over the ABI (the only place these tests hold raw handles), and the
//! closed-form plant of `examples/c/plant.h`, written in Rust operation for
//! operation, with a seeded replay of estimation errors.

#![allow(dead_code)]

use std::path::Path;
use std::ptr;
use std::sync::{Arc, OnceLock};

use anytime::Tables;
use anytime_rmpc::*;
use sim::Scenario;
use sim::offline::SetStore;

/// The scenario of the examples.
pub const SCENARIO: &str = "paper-scaled-cost";
/// Its α.
pub const ALPHA: f64 = 100.0;
/// Its x₀.
pub const X0: [f64; 4] = [30.0, 30.0, 0.0, 0.0];
/// Its number of steps.
pub const STEPS: usize = 400;

/// The prepared experiment of [`SCENARIO`].
pub fn experiment() -> sim::Experiment {
    Scenario::resolve(SCENARIO, None).unwrap().prepare().unwrap()
}

/// The tables of [`SCENARIO`], built once per test binary with the shipped
/// terminal sets.
pub fn tables() -> Arc<Tables> {
    static TABLES: OnceLock<Arc<Tables>> = OnceLock::new();
    TABLES
        .get_or_init(|| {
            let exp = experiment();
            let store: Arc<dyn mpc::TerminalStore> = Arc::new(SetStore::standard(None));
            Arc::new(exp.build_tables(Some(store), None).unwrap())
        })
        .clone()
}

/// The bytes of the tables file of [`tables`].
pub fn tables_bytes() -> &'static [u8] {
    static BYTES: OnceLock<Vec<u8>> = OnceLock::new();
    BYTES.get_or_init(|| tables().to_bytes().unwrap())
}

/// The thread's last-error message.
pub fn last_error() -> String {
    let mut buf = vec![0u8; 2048];
    // SAFETY: `buf` holds `buf.len()` writable bytes.
    let n = unsafe { rmpc_last_error(buf.as_mut_ptr().cast(), buf.len()) };
    buf.truncate(n.min(buf.len() - 1));
    String::from_utf8(buf).unwrap()
}

/// A failed call: its status and message.
pub type Failure = (RmpcStatus, String);

fn check(s: RmpcStatus) -> Result<(), Failure> {
    if s == RmpcStatus::Ok { Ok(()) } else { Err((s, last_error())) }
}

/// An owned tables handle.
#[derive(Debug)]
pub struct TablesHandle(pub *mut RmpcTables);

impl TablesHandle {
    /// `rmpc_tables_load_buffer`.
    pub fn from_bytes(bytes: &[u8], expect: Option<&str>) -> Result<Self, Failure> {
        let expect = expect.map(|e| std::ffi::CString::new(e).unwrap());
        let mut t = ptr::null_mut();
        // SAFETY: `bytes` is readable for its length, `expect` is null or a
        // C string, `t` is writable.
        let s = unsafe {
            rmpc_tables_load_buffer(
                bytes.as_ptr(),
                bytes.len(),
                expect.as_ref().map_or(ptr::null(), |e| e.as_ptr()),
                &mut t,
            )
        };
        check(s).map(|()| TablesHandle(t))
    }

    /// `rmpc_tables_load_file`.
    pub fn from_file(path: &Path, expect: Option<&str>) -> Result<Self, Failure> {
        use std::os::unix::ffi::OsStrExt;
        let path = std::ffi::CString::new(path.as_os_str().as_bytes()).unwrap();
        let expect = expect.map(|e| std::ffi::CString::new(e).unwrap());
        let mut t = ptr::null_mut();
        // SAFETY: C strings (or null) and a writable out pointer.
        let s = unsafe {
            rmpc_tables_load_file(
                path.as_ptr(),
                expect.as_ref().map_or(ptr::null(), |e| e.as_ptr()),
                &mut t,
            )
        };
        check(s).map(|()| TablesHandle(t))
    }

    /// `(nx, nu, n_modes)`.
    pub fn dims(&self) -> (usize, usize, usize) {
        // SAFETY: a live handle.
        unsafe { (rmpc_tables_nx(self.0), rmpc_tables_nu(self.0), rmpc_tables_n_modes(self.0)) }
    }
}

impl Drop for TablesHandle {
    fn drop(&mut self) {
        // SAFETY: a live handle (or null), freed once.
        unsafe { rmpc_tables_free(self.0) }
    }
}

/// An owned controller handle.
#[derive(Debug)]
pub struct ControllerHandle(pub *mut RmpcController);

impl ControllerHandle {
    /// `rmpc_controller_new`.
    pub fn new(t: &TablesHandle, options: &RmpcControllerOptions) -> Result<Self, Failure> {
        let mut c = ptr::null_mut();
        // SAFETY: a live tables handle, valid options (their `u_prev`
        // pointer is the caller's business) and a writable out pointer.
        let s = unsafe { rmpc_controller_new(t.0, options, &mut c) };
        check(s).map(|()| ControllerHandle(c))
    }

    /// `rmpc_controller_prime`.
    pub fn prime(&mut self, x: &[f64]) -> Result<(), Failure> {
        // SAFETY: a live handle; `x` is readable for its length.
        check(unsafe { rmpc_controller_prime(self.0, x.as_ptr(), x.len()) })
    }

    /// `rmpc_controller_prepare`: the number of problems solved.
    pub fn prepare(&mut self) -> Result<usize, Failure> {
        let mut n = usize::MAX;
        // SAFETY: a live handle; `n` is valid for a write.
        check(unsafe { rmpc_controller_prepare(self.0, &mut n) })?;
        Ok(n)
    }

    /// `rmpc_controller_step` (the status is returned, not checked).
    pub fn step(
        &mut self,
        x: &[f64],
        latency: f64,
        out: &mut RmpcStepResult,
        input: &mut [f64],
        costs: &mut [f64],
    ) -> RmpcStatus {
        // SAFETY: a live handle, buffers valid for their lengths.
        unsafe {
            rmpc_controller_step(
                self.0,
                x.as_ptr(),
                x.len(),
                latency,
                out,
                input.as_mut_ptr(),
                input.len(),
                costs.as_mut_ptr(),
                costs.len(),
            )
        }
    }

    /// `rmpc_controller_step_missing`.
    pub fn step_missing(
        &mut self,
        out: &mut RmpcStepResult,
        input: &mut [f64],
        costs: &mut [f64],
    ) -> RmpcStatus {
        // SAFETY: a live handle, buffers valid for their lengths.
        unsafe {
            rmpc_controller_step_missing(
                self.0,
                out,
                input.as_mut_ptr(),
                input.len(),
                costs.as_mut_ptr(),
                costs.len(),
            )
        }
    }

    /// `rmpc_controller_reset` (`None`: u₋₁ = 0).
    pub fn reset(&mut self, mode: u32, u_prev: Option<&[f64]>) -> Result<(), Failure> {
        let (p, n) = u_prev.map_or((ptr::null(), 0), |u| (u.as_ptr(), u.len()));
        // SAFETY: a live handle; `p` null or readable for `n` doubles.
        check(unsafe { rmpc_controller_reset(self.0, mode, p, n) })
    }

    /// `rmpc_controller_current_mode`.
    pub fn current_mode(&mut self) -> u32 {
        let mut m = u32::MAX;
        // SAFETY: a live handle, a writable `u32`.
        check(unsafe { rmpc_controller_current_mode(self.0, &mut m) }).unwrap();
        m
    }
}

impl Drop for ControllerHandle {
    fn drop(&mut self) {
        // SAFETY: a live handle (or null), freed once.
        unsafe { rmpc_controller_free(self.0) }
    }
}

/// A zeroed step result.
pub fn empty_result() -> RmpcStepResult {
    RmpcStepResult {
        current_mode: u32::MAX,
        next_mode: u32::MAX,
        fallback: false,
        estimate_fault: RmpcEstimateFault::None,
        modes_solved: 0,
        modes_feasible: 0,
        qp_iterations: 0,
        elapsed_ns: 0,
    }
}

/// The plant of `examples/c/plant.h`, the same operations in the same order.
#[derive(Debug, Clone)]
pub struct Plant {
    pub a: [[f64; 4]; 4],
    pub b1: [[f64; 2]; 4],
    pub b2: [[f64; 2]; 4],
}

impl Plant {
    /// `plant_init`.
    pub fn new(t: f64, delay: f64) -> Self {
        let mut p = Plant { a: [[0.0; 4]; 4], b1: [[0.0; 2]; 4], b2: [[0.0; 2]; 4] };
        for i in 0..4 {
            p.a[i][i] = 1.0;
        }
        p.a[0][2] = t;
        p.a[1][3] = t;
        let s = t - delay;
        let pos1 = 0.5 * (t * t - s * s);
        let pos2 = 0.5 * s * s;
        for j in 0..2 {
            p.b1[j][j] = pos1;
            p.b1[2 + j][j] = delay;
            p.b2[j][j] = pos2;
            p.b2[2 + j][j] = s;
        }
        p
    }

    /// `plant_step`.
    pub fn step(&self, x: &[f64; 4], u_prev: &[f64; 2], u: &[f64; 2]) -> [f64; 4] {
        let mut next = [0.0; 4];
        for i in 0..4 {
            let mut acc = 0.0;
            for j in 0..4 {
                acc += self.a[i][j] * x[j];
            }
            for j in 0..2 {
                acc += self.b1[i][j] * u_prev[j];
            }
            for j in 0..2 {
                acc += self.b2[i][j] * u[j];
            }
            next[i] = acc;
        }
        next
    }
}

/// One replayed step (the lines of a replay file, `examples/c/plant.h`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Replay {
    /// `ok e0 e1 e2 e3`.
    OnTime([f64; 4]),
    /// `late e0 e1 e2 e3`: delivered after 2δₖ.
    Late([f64; 4]),
    /// `missing`.
    Missing,
}

/// `steps` replayed steps from `seed`: normalized errors uniform in
/// [−1, 1)⁴, a missing estimate with probability `missing` and a late one
/// with probability `late` (never at step 0).
pub fn replay(seed: u64, steps: usize, missing: f64, late: f64) -> Vec<Replay> {
    let mut rng = testkit::Lcg::new(seed);
    (0..steps)
        .map(|k| {
            let r = 0.5 * (rng.next_f64() + 1.0);
            let e = [rng.next_f64(), rng.next_f64(), rng.next_f64(), rng.next_f64()];
            if k > 0 && r < missing {
                Replay::Missing
            } else if k > 0 && r < missing + late {
                Replay::Late(e)
            } else {
                Replay::OnTime(e)
            }
        })
        .collect()
}

/// The text of a replay file (every float in its shortest exact form).
pub fn replay_text(steps: &[Replay]) -> String {
    let mut s = String::from("# normalized estimation errors, one step per line\n");
    for r in steps {
        let line = match r {
            Replay::OnTime(e) => format!("ok {:e} {:e} {:e} {:e}", e[0], e[1], e[2], e[3]),
            Replay::Late(e) => format!("late {:e} {:e} {:e} {:e}", e[0], e[1], e[2], e[3]),
            Replay::Missing => "missing".to_string(),
        };
        s.push_str(&line);
        s.push('\n');
    }
    s
}
