//! The mode table Δ = {(δ_i, ε_i, π_i)}.

/// One estimator mode: delay δ, error bound ε and estimation cost π(δ).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Mode {
    /// Worst-case delay δ from sampling to actuation, in seconds (0 ≤ δ ≤ T).
    pub delay: f64,
    /// Error bound ε ≥ 0: the estimate satisfies ‖x − x̂‖ ≤ ε.
    pub eps: f64,
    /// Estimation cost π(δ) ≥ 0, weighted by α in the mode choice.
    pub penalty: f64,
}

impl Mode {
    /// A mode (δ, ε, π).
    pub fn new(delay: f64, eps: f64, penalty: f64) -> Self {
        Mode { delay, eps, penalty }
    }
}
