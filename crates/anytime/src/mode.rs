//! The mode table Δ = {(δ_i, ε_i, π_i)}, each mode with its error set
//! $\mathcal E(\varepsilon_i) = \varepsilon_i\bar{\mathcal E}_i$.

use mpc::{ErrorShape, RmpcConfig};

/// One estimator mode: delay δ, error bound ε and estimation cost π(δ), and
/// the unit shape $\bar{\mathcal E}$ of its error set $\mathcal
/// E(\varepsilon) = \varepsilon\bar{\mathcal E}$ (`None`: the paper's ball
/// $\{e : \|e\| \le 1\}$ of [`RmpcConfig::error_norm`]).
///
/// The shape is not part of the serde form of a mode (so that the modes of
/// the paper's form are encoded as before shapes existed); the tables file
/// stores it separately ([`crate::artifact`]).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Mode {
    /// Worst-case delay δ from sampling to actuation, in seconds (0 ≤ δ ≤ T).
    pub delay: f64,
    /// Error bound ε ≥ 0: the estimate satisfies $x - \hat x \in
    /// \varepsilon\bar{\mathcal E}$ (‖x − x̂‖ ≤ ε for the paper's ball).
    pub eps: f64,
    /// Estimation cost π(δ) ≥ 0, weighted by α in the mode choice.
    pub penalty: f64,
    /// The unit error set $\bar{\mathcal E}$ (`None`: the ball of
    /// [`RmpcConfig::error_norm`]).
    #[serde(skip)]
    pub shape: Option<ErrorShape>,
}

impl Mode {
    /// A mode (δ, ε, π) with the paper's error ball.
    pub fn new(delay: f64, eps: f64, penalty: f64) -> Self {
        Mode { delay, eps, penalty, shape: None }
    }

    /// A mode whose error set is the box $\{e : |e_s| \le r_s\}$ of the
    /// radii `radii`, one per state (a vector ε): ε is the largest radius
    /// and the shape [`ErrorShape::from_radii`].
    ///
    /// # Errors
    /// [`mpc::Error::BadErrorShape`] for no radii or a negative or
    /// non-finite one.
    pub fn with_radii(delay: f64, radii: &[f64], penalty: f64) -> mpc::Result<Self> {
        let (eps, shape) = ErrorShape::from_radii(radii)?;
        Ok(Mode { delay, eps, penalty, shape: Some(shape) })
    }

    /// This mode with the unit error set `shape`.
    #[must_use]
    pub fn with_shape(mut self, shape: ErrorShape) -> Self {
        self.shape = Some(shape);
        self
    }

    /// The unit error set $\bar{\mathcal E}$ in force: the mode's own, or
    /// the ball of `cfg.error_norm`.
    pub fn error_shape(&self, cfg: &RmpcConfig) -> ErrorShape {
        self.shape.clone().unwrap_or(ErrorShape::Ball(cfg.error_norm))
    }
}
