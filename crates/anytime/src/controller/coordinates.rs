//! The plant's coordinates and the tables' (deviations from the set-point,
//! [`crate::OperatingPoint`]), and the applied input.
//!
//! The controller's interface is in the plant's coordinates: estimates,
//! `u_prev` of the options and of [`Controller::reset`], the input of
//! [`Decision::Apply`] and [`Controller::previous_input`]. Inside, every
//! solve, plan and the stored $u_{k-1}$ are in the tables' coordinates:
//! $\hat x - x_s$ and $u - u_s$. Without a set-point the two are the same,
//! and nothing is added or subtracted (not even zeros: the bits of every
//! value are as before set-points existed).

use faer::{Col, ColRef};

use super::Controller;
use crate::operating::{add_into, subtract_into};
use crate::step::Decision;

/// Moves `u` onto the violated rows of $\mathcal U$ that it violates by at
/// most `tol` (round-off of the QP solution; rows have unit norm), so that
/// the applied input lies in $\mathcal U$. For a box this is exact
/// clipping. A larger violation is left as it is, to be seen in the margins.
pub(super) fn clip_to_input_set(rows: &[(Col<f64>, f64)], tol: f64, u: &mut Col<f64>) {
    for (a, b) in rows {
        let v = (0..u.nrows()).map(|i| a[i] * u[i]).sum::<f64>() - b;
        if v > 0.0 && v <= tol {
            for i in 0..u.nrows() {
                u[i] -= v * a[i];
            }
        }
    }
}

/// The rows of $\mathcal Z$ that constrain $u_{k-1}$ only (those of $\mathcal U$).
pub(super) fn input_rows(cfg: &mpc::RmpcConfig) -> Vec<(Col<f64>, f64)> {
    let (nx, nu) = (cfg.plant.nx(), cfg.plant.nu());
    let z = &cfg.constraints;
    (0..z.nrows())
        .filter(|&i| (0..nx).all(|j| z.a()[(i, j)] == 0.0))
        .map(|i| (Col::from_fn(nu, |j| z.a()[(i, nx + j)]), z.b()[i]))
        .collect()
}

fn set_apply(decision: &mut Decision, mode: usize, u: ColRef<'_, f64>) {
    match decision {
        Decision::Apply { mode: m, input } if input.nrows() == u.nrows() => {
            *m = mode;
            input.copy_from(u);
        }
        _ => *decision = Decision::Apply { mode, input: u.to_owned() },
    }
}

/// `raw − offset` into `out` when there is an offset, else `raw` itself.
pub(super) fn deviation<'a>(
    raw: ColRef<'a, f64>,
    offset: Option<ColRef<'_, f64>>,
    out: &'a mut Col<f64>,
) -> ColRef<'a, f64> {
    match offset {
        Some(c) => {
            subtract_into(raw, c, out);
            out.as_ref()
        }
        None => raw,
    }
}

impl Controller {
    /// $x_s$, if the tables have a set-point.
    pub(super) fn x_s(&self) -> Option<ColRef<'_, f64>> {
        self.tables.operating_point().map(|op| op.x())
    }

    /// The applied input in the plant's coordinates from the stored
    /// $u_{k-1}$ (tables' coordinates), and the decision to apply it.
    pub(super) fn apply(&mut self, decision: &mut Decision, mode: usize) {
        match self.tables.operating_point() {
            Some(op) => add_into(self.u_prev.as_ref(), op.u(), &mut self.applied),
            None => self.applied.copy_from(&self.u_prev),
        }
        set_apply(decision, mode, self.applied.as_ref());
    }

    /// Sets the stored $u_{k-1}$ from `raw` (plant's coordinates) and the
    /// applied input to `raw`.
    pub(super) fn set_previous(&mut self, raw: ColRef<'_, f64>) {
        self.applied.copy_from(raw);
        match self.tables.operating_point() {
            Some(op) => subtract_into(raw, op.u(), &mut self.u_prev),
            None => self.u_prev.copy_from(raw),
        }
    }
}
