//! From a [`Scenario`] to the library types of `mpc` and `anytime`.
//!
//! This module owns the translation of the scenario's plain data into an
//! [`mpc::RmpcConfig`] (plant, $T$, $\mathcal Z = \mathcal S \times
//! \mathcal U$, $\mathcal W$, the error norm, $Q$, $R$, $N$, the candidate
//! feedback and the terminal options) and the mode table
//! $\Delta = \{(\delta_i, \varepsilon_i, \pi_i)\}$.

use std::sync::Arc;

use mpc::{ContinuousLti, Feedback, RmpcConfig, TerminalChoice, TerminalOptions};
use polytope::{Ball, Hyperrectangle, Point};

use crate::error::Error;
use crate::scenario::{
    DisturbanceSpec, FeedbackSpec, Scenario, TerminalMethodSpec, to_col, to_mat,
};

impl Scenario {
    /// The disturbance set $\mathcal W$ ($\{0\}$ for `none`).
    ///
    /// # Errors
    /// [`Error::Polytope`] for sets the polytope crate rejects (a validated
    /// scenario never has one).
    pub fn disturbance_set(&self) -> Result<mpc::Disturbance, Error> {
        let n = self.n();
        Ok(match &self.disturbance {
            DisturbanceSpec::None {} => Arc::new(Point::origin(n)),
            DisturbanceSpec::Box { lo, hi } | DisturbanceSpec::Replay { lo, hi, .. } => {
                Arc::new(Hyperrectangle::from_bounds(to_col(lo).as_ref(), to_col(hi).as_ref())?)
            }
            DisturbanceSpec::Ball { norm, radius } => {
                Arc::new(Ball::centered(norm.norm(), n, *radius)?)
            }
        })
    }

    /// The terminal-set options.
    pub fn terminal_options(&self) -> TerminalOptions {
        let choice = match self.terminal.method {
            TerminalMethodSpec::MaxRci => TerminalChoice::MaxRci { fallback: true },
            TerminalMethodSpec::MaxRciStrict => TerminalChoice::MaxRci { fallback: false },
            TerminalMethodSpec::InsideOut => TerminalChoice::InsideOutGrowth,
            TerminalMethodSpec::MaxRpiLqr => TerminalChoice::MaxRpiLqr,
        };
        TerminalOptions {
            choice,
            max_iter: self.terminal.max_iter,
            growth_iter: self.terminal.growth_iter,
            ..TerminalOptions::default()
        }
    }

    /// The robust MPC problem of the scenario.
    ///
    /// # Errors
    /// [`Error::Scenario`] or [`Error::Mpc`] if a part is rejected (a
    /// validated scenario never is).
    pub fn rmpc_config(&self) -> Result<RmpcConfig, Error> {
        let plant = ContinuousLti::new(to_mat(&self.plant.a), to_mat(&self.plant.b))?;
        let feedback = match &self.feedback {
            FeedbackSpec::Lqr { q, r } => Feedback::Lqr { q: to_mat(q), r: to_mat(r) },
            FeedbackSpec::Gain { k } => Feedback::Gain(to_mat(k)),
        };
        let cfg = RmpcConfig {
            plant,
            period: self.plant.period,
            constraints: self.z_set()?,
            disturbance: self.disturbance_set()?,
            error_norm: self.error_norm.norm(),
            q: to_mat(&self.cost.q),
            r: to_mat(&self.cost.r),
            horizon: self.horizon,
            feedback,
            terminal: self.terminal_options(),
            tol: polytope::Tol::DEFAULT,
        };
        cfg.validate()?;
        Ok(cfg)
    }
}
