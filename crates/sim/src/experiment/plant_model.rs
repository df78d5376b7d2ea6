//! The plant of a scenario, as the problem's [`PlantModel`] and the true
//! [`Plant`] of the closed loop.
//!
//! This module owns the one reading of `[plant]` after its values were
//! checked: a continuous plant $(A_c, B_c)$ sampled with every mode's delay
//! by paper eq. (2) (with the overflow checks of $e^{[A_c\,B_c]T}$ made
//! before the exponential is attempted), or a discrete plant $(A, B)$ whose
//! delays are 0 or T (eq. 2 with $(B_1, B_2) = (0, B)$ or $(B, 0)$, see
//! [`mpc::DiscreteLti::delayed`]).

use mpc::{ContinuousLti, DiscreteLti, PlantModel};

use crate::plant::Plant;
use crate::scenario::{FieldPath, PlantKind, R, Reason, Scenario, invalid, to_mat};

/// The largest $\|[A_c\,B_c]\|_\infty T$ whose exponential is attempted:
/// $e^{700}$ is near the largest double.
const EXP_LIMIT: f64 = 700.0;

impl Scenario {
    /// The problem's plant and the true plant sampled for each of `delays`
    /// (the modes' delays, already checked against the period and, for a
    /// discrete plant, against 0 and T).
    ///
    /// # Errors
    /// [`Reason::Magnitude`] at `plant.a` or `plant.b` when the sampling of
    /// a continuous plant would overflow; [`Reason::EmptySet`] at `plant.a`
    /// for matrices the library refuses (a checked scenario has none).
    pub(super) fn plant_models(&self, delays: &[f64]) -> R<(PlantModel, Plant)> {
        let plant_field = FieldPath::key("plant");
        let (a, b) = (to_mat(&self.plant.a), to_mat(&self.plant.b));
        let refused = |_| invalid(plant_field.then("a"), Reason::EmptySet);
        let sys: PlantModel = match self.plant.kind {
            PlantKind::Continuous => {
                self.check_exponential()?;
                ContinuousLti::new(a, b).map_err(refused)?.into()
            }
            PlantKind::Discrete => DiscreteLti::new(a, b).map_err(refused)?.into(),
        };
        // e^{A_c T} of eq. (2), once per mode: an overflow names the plant.
        let overflow = || {
            invalid(
                plant_field.then("a"),
                Reason::Magnitude {
                    value: inf_norm(&self.plant.a) * self.plant.period,
                    limit: EXP_LIMIT,
                    what: "e^{A_c T} (the discretization of eq. 2)",
                },
            )
        };
        let plant = Plant::new(&sys, self.plant.period, delays).map_err(|_| overflow())?;
        if !plant.is_finite() {
            return Err(overflow());
        }
        Ok((sys, plant))
    }

    /// The scaling and squaring of $e^{MT}$ ($M = [A_c\,B_c; 0\,0]$, eq. 2)
    /// needs $\|M\| T$ finite and moderate: checked before the exponential
    /// is attempted.
    fn check_exponential(&self) -> R<()> {
        let aug = self
            .plant
            .a
            .iter()
            .zip(&self.plant.b)
            .map(|(ra, rb)| ra.iter().chain(rb).map(|v| v.abs()).sum::<f64>())
            .fold(0.0, f64::max)
            * self.plant.period;
        if aug.is_nan() || aug > EXP_LIMIT {
            let t = self.plant.period;
            let field = if inf_norm(&self.plant.a) * t > EXP_LIMIT / 2.0 { "a" } else { "b" };
            return Err(invalid(
                FieldPath::key("plant").then(field),
                Reason::Magnitude {
                    value: aug,
                    limit: EXP_LIMIT,
                    what: "e^{[A_c B_c] T} (the discretization of eq. 2; ‖[A_c B_c]‖·T)",
                },
            ));
        }
        Ok(())
    }
}

/// ‖A‖_∞, the largest absolute row sum.
fn inf_norm(rows: &[Vec<f64>]) -> f64 {
    rows.iter().map(|r| r.iter().map(|v| v.abs()).sum::<f64>()).fold(0.0, f64::max)
}
