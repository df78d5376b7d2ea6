//! The online step of [`Controller`]: Algorithm 1, lines 4–8 (one solve of
//! problem (9) per mode, the choice of the mode, the input at the delayed
//! actuation instant), a step without an estimate (the shifted plan of
//! eq. 15), the seeding of a row's working sets after a mode switch, and
//! the preparation phase ([`Controller::prepare`]).

use super::coordinates::clip_to_input_set;
use super::{Controller, Pair};
use crate::step::{Decision, EstimateFault, ModeOutcome, Step};
use faer::ColRef;
use mpc::{Parallelism, QpStatus};
use rayon::prelude::*;
use std::time::Instant;

impl Controller {
    pub(super) fn step_without_estimate(&mut self, fault: EstimateFault, out: &mut Step) {
        let start = Instant::now();
        out.modes.clear();
        out.current_mode = self.current;
        out.estimate_fault = Some(fault);
        out.fallback = false;
        self.cap_next = false;
        match self.shifted_plan_input(None) {
            Some(mode) => {
                out.fallback = true;
                self.apply(&mut out.decision, mode);
            }
            None => out.decision = Decision::NoneFeasible,
        }
        out.elapsed = start.elapsed();
    }

    /// Before row `row` is solved: if the last row solved was another one
    /// (a mode switch), each of its pairs is seeded with the final working
    /// set of the same candidate under that row. The problems of the new
    /// current mode were last solved many steps ago (or only at `prime`), so
    /// their own working sets are stale; the pairs of the same candidates
    /// under the previous current mode were solved at the last step, from
    /// nearly the same state, and have the same constraint rows (the two
    /// pairs differ only in the model of the first prediction step).
    fn seed_row(&mut self, row: usize) {
        if let Some(prev) = self.last_row.filter(|&r| r != row) {
            let (src, dst) = two_rows(&mut self.pairs, prev, row);
            for p in dst.iter_mut() {
                p.seed.clear();
                if let Some(s) = src.iter().find(|s| s.mode == p.mode) {
                    p.seed.extend_from_slice(s.solver.working_set());
                }
            }
        }
        self.last_row = Some(row);
    }

    /// The preparation phase of a real-time loop: call it after the input of
    /// a step is applied and before the next estimate arrives (the time that
    /// does not count towards the delay δ, as in the preparation/feedback
    /// split of real-time iteration schemes). It solves the problems of the
    /// mode in force once at the state the plan predicts for the next
    /// sample, $\bar x_{k+1|k}$ (eq. 9b), so that the next step starts from
    /// working sets made for a state within the estimation error and the
    /// disturbance of its own: the transient's active-set changes happen
    /// here, outside the timed step, and its data is in cache. After a step
    /// that switched mode, the new mode's problems start from the working
    /// sets of the mode just left.
    ///
    /// It solves once per step: a second call, a call before the first step
    /// that solved its problems, after `prime`, or after a step without an
    /// estimate (no new plan) does nothing. The controller's state (mode,
    /// $u_{k-1}$, plan) is unchanged; the next step's decisions are the same
    /// up to the round-off of the QP solutions (its solves start from other
    /// working sets). It allocates nothing and returns the number of
    /// problems it solved.
    pub fn prepare(&mut self) -> usize {
        if self.prepared || !self.plan.valid || self.last_row.is_none() {
            return 0;
        }
        self.prepared = true;
        let next = self.current;
        // x̄_{k+1|k}: the first prediction step (Â(δ_k), B̂(δ_k)) of the plan.
        let nx = self.predicted.nrows();
        {
            let qp = &self.tables.pairs(self.plan.current)
                [self.slots[self.plan.current][self.plan.slot]]
                .qp;
            let [(a1, b1), _] = qp.models();
            let (z0, u) = (&self.plan.z0, &self.plan.u);
            for i in 0..nx {
                let mut v = 0.0;
                for j in 0..z0.nrows() {
                    v += a1[(i, j)] * z0[j];
                }
                for j in 0..b1.ncols() {
                    v += b1[(i, j)] * u[j];
                }
                self.predicted[i] = v;
            }
        }
        if !self.predicted.is_all_finite() {
            return 0;
        }
        self.seed_row(next);
        let eps = self.tables.modes()[next].eps;
        let problems = self.tables.pairs(next);
        let slots = &self.slots[next];
        let (x, u_prev) = (self.predicted.as_ref(), self.u_prev.as_ref());
        let row = &mut self.pairs[next];
        for (i, p) in row.iter_mut().enumerate() {
            p.solve(&problems[slots[i]].qp, x, u_prev, eps);
        }
        row.len()
    }

    pub(super) fn solve_step(&mut self, x_hat: ColRef<'_, f64>, out: &mut Step) {
        let start = Instant::now();
        self.prepared = false;
        self.seed_row(self.current);
        let parallelism = self.effective_parallelism();
        let modes = self.tables.modes();
        let eps_k = modes[self.current].eps;
        let u_prev = self.u_prev.as_ref();
        let problems = self.tables.pairs(self.current);
        let slots = &self.slots[self.current];
        let solve = |(i, p): (usize, &mut Pair)| {
            p.solve(&problems[slots[i]].qp, x_hat, u_prev, eps_k);
        };
        let row = &mut self.pairs[self.current];
        match parallelism {
            Parallelism::Rayon => row.par_iter_mut().enumerate().for_each(solve),
            _ => row.iter_mut().enumerate().for_each(solve),
        }
        let mut best: Option<(usize, f64)> = None;
        let mut in_force: Option<f64> = None;
        let mut undecided = false;
        out.modes.clear();
        for (slot, p) in row.iter().enumerate() {
            let o = &p.outcome;
            let solved = o.status == QpStatus::Solved;
            let total = if solved {
                let est = self.alpha * modes[p.mode].penalty;
                self.scorer.score(
                    self.current,
                    p.mode,
                    o.cost,
                    est,
                    p.ws.z0.as_ref(),
                    p.ws.u.as_ref(),
                )
            } else {
                f64::INFINITY
            };
            if solved && best.is_none_or(|(_, b)| total < b) {
                best = Some((slot, total));
            }
            if solved && p.mode == self.current {
                in_force = Some(total);
            }
            undecided |= matches!(
                o.status,
                QpStatus::NumericalFailure | QpStatus::MaxIterations | QpStatus::TimeLimit
            );
            out.modes.push(ModeOutcome {
                mode: p.mode,
                status: o.status,
                cost: o.cost,
                total,
                elapsed: o.elapsed,
                iterations: o.iterations,
            });
        }
        out.current_mode = self.current;
        out.fallback = false;
        out.estimate_fault = None;
        // A rule with hysteresis keeps the mode in force (solved at this step).
        if let (Some((_, b)), Some(c)) = (best, in_force)
            && !self.scorer.switches(b, Some(c))
        {
            best = row.iter().position(|p| p.mode == self.current).map(|slot| (slot, c));
        }
        match best {
            Some((slot, _)) => {
                let p = &row[slot];
                let nu = self.u_prev.nrows();
                let mode = p.mode;
                for i in 0..nu {
                    self.u_prev[i] = p.ws.u[i];
                }
                clip_to_input_set(&self.input_rows, self.tol_abs, &mut self.u_prev);
                self.plan.current = self.current;
                self.plan.slot = slot;
                self.plan.z0.copy_from(&p.ws.z0);
                self.plan.u.copy_from(&p.ws.u);
                self.plan.valid = true;
                self.shifted = None;
                self.current = mode;
                self.apply(&mut out.decision, mode);
            }
            None if undecided && (self.plan.valid || self.shifted.is_some()) => {
                match self.shifted_plan_input(Some(x_hat)) {
                    Some(mode) => {
                        out.fallback = true;
                        self.apply(&mut out.decision, mode);
                    }
                    None => out.decision = Decision::NoneFeasible,
                }
            }
            None => out.decision = Decision::NoneFeasible,
        }
        out.elapsed = start.elapsed();
    }
}

/// Row `a` (shared) and row `b` (mutable) of `pairs`, `a != b`.
fn two_rows(pairs: &mut [Vec<Pair>], a: usize, b: usize) -> (&[Pair], &mut [Pair]) {
    if a < b {
        let (lo, hi) = pairs.split_at_mut(b);
        (&lo[a], &mut hi[0])
    } else {
        let (lo, hi) = pairs.split_at_mut(a);
        (&hi[0], &mut lo[b])
    }
}
