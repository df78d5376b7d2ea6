//! [`Controller::calibrate`]: what [`Parallelism::Auto`] resolves to.

use std::time::Instant;

use faer::ColRef;

use super::Controller;
use crate::error::{Error, Result};
use crate::options::ControllerOptions;
use crate::parallel::{Calibration, median};
use crate::step::{Decision, Step};
use mpc::Parallelism;

impl Controller {
    /// Measures whether this controller's steps run faster sequentially or
    /// on rayon's pool, for [`Parallelism::Auto`]: two twins built on the
    /// same tables with the same options (one sequential, one on rayon),
    /// primed at `x_hat`, step in lockstep through `steps` steps of a
    /// nominal closed loop from `x_hat` (the model of eq. 2 with the mode in
    /// force, no error, no disturbance), each step timed in both, in
    /// alternating order (so that a burst of machine noise hits both); the
    /// medians decide ([`Calibration::choice`]). The twins decide the same
    /// at every step, so they do the same work. The loop is the start of a
    /// run, where the constraints bind and the solves are longest. This
    /// controller's state is untouched (it solves nothing), so decisions do
    /// not depend on whether or what it measured. It allocates the twins.
    ///
    /// # Errors
    /// As [`Controller::new`] (not expected: this controller's options were
    /// accepted).
    ///
    /// # Panics
    /// If `x_hat` has the wrong length.
    #[track_caller]
    pub fn calibrate(&mut self, x_hat: ColRef<'_, f64>, steps: usize) -> Result<Calibration> {
        let twin = |parallelism| {
            let options = ControllerOptions {
                initial_mode: self.current,
                u_prev: Some(self.applied.clone()),
                parallelism,
                ..self.options.clone()
            };
            let mut t = Self::build(self.tables.clone(), self.fixed, options)?;
            t.set_solver_limits(self.limits);
            t.prime(x_hat)?;
            Ok::<_, Error>(t)
        };
        let mut twins = [twin(Parallelism::Sequential)?, twin(Parallelism::Rayon)?];
        let steps = steps.max(1);
        let mut times = [Vec::with_capacity(steps), Vec::with_capacity(steps)];
        let mut outs = [Step::empty(), Step::empty()];
        let mut x = x_hat.to_owned();
        for i in 0..steps {
            // In the plant's coordinates, as the estimates: with a set-point
            // (x_s, u_s) is a steady state of eq. (2), so the raw model holds.
            let (mode, u_prev) = (twins[0].current, twins[0].applied.clone());
            // Alternate which goes first, so that neither always runs on a
            // cache the other warmed.
            let order = if i % 2 == 0 { [0, 1] } else { [1, 0] };
            for which in order {
                let t = Instant::now();
                twins[which].step_into(x.as_ref(), &mut outs[which]);
                times[which].push(t.elapsed());
                twins[which].prepare();
            }
            // The nominal plant of eq. (2) in the mode in force.
            let (Decision::Apply { input, .. }, Some(data)) =
                (&outs[0].decision, self.tables.mode_data(mode))
            else {
                break;
            };
            let d = data.delayed();
            x = &d.a * &x + &d.b1 * &u_prev + &d.b2 * input;
            if !x.is_all_finite() {
                break;
            }
        }
        let [mut seq, mut par] = times;
        let n = seq.len();
        // With at most one problem per step there is nothing to share out:
        // rayon runs it on the calling thread, and any difference measured
        // is noise.
        let threads = if self.pairs.iter().all(|row| row.len() <= 1) {
            1
        } else {
            rayon::current_num_threads()
        };
        let cal = Calibration::new(median(&mut seq), median(&mut par), n, threads);
        self.calibration = Some(cal);
        Ok(cal)
    }
}
