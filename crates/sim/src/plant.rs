//! The true plant of a closed-loop run.
//!
//! This module owns the simulated plant, paper eq. (2):
//! $x_{k+1} = A x_k + B_1(\delta_k) u_{k-1} + B_2(\delta_k) u_k + w_k$, with
//! the delay $\delta_k$ of the mode in force at step $k$. The matrices of
//! every mode are computed once (by [`mpc::PlantModel::delayed`]: the
//! sampling of a continuous plant, or a discrete plant's $(A, B)$ split at
//! $\delta = 0$ or $\delta = T$).

use faer::{Col, ColRef, Mat};
use mpc::PlantModel;

/// $A$ and, per mode, $B_1(\delta_i)$ and $B_2(\delta_i)$.
#[derive(Debug, Clone)]
pub struct Plant {
    a: Mat<f64>,
    b1: Vec<Mat<f64>>,
    b2: Vec<Mat<f64>>,
}

impl Plant {
    /// Samples `sys` with period `period` for each delay of `delays`.
    ///
    /// # Errors
    /// As [`mpc::PlantModel::delayed`].
    pub fn new(sys: &PlantModel, period: f64, delays: &[f64]) -> Result<Self, mpc::Error> {
        let mut a = Mat::zeros(sys.nx(), sys.nx());
        let mut b1 = Vec::with_capacity(delays.len());
        let mut b2 = Vec::with_capacity(delays.len());
        for &d in delays {
            let m = sys.delayed(period, d)?;
            a = m.a;
            b1.push(m.b1);
            b2.push(m.b2);
        }
        Ok(Plant { a, b1, b2 })
    }

    /// Whether every matrix is finite (an overflowing discretization is not).
    pub fn is_finite(&self) -> bool {
        self.a.is_all_finite()
            && self.b1.iter().all(|m| m.is_all_finite())
            && self.b2.iter().all(|m| m.is_all_finite())
    }

    /// Number of modes.
    pub fn modes(&self) -> usize {
        self.b1.len()
    }

    /// $A$.
    pub fn a(&self) -> &Mat<f64> {
        &self.a
    }

    /// $B_1(\delta_i)$.
    ///
    /// # Panics
    /// If `mode` is out of range.
    #[track_caller]
    pub fn b1(&self, mode: usize) -> &Mat<f64> {
        &self.b1[mode]
    }

    /// $B_2(\delta_i)$.
    ///
    /// # Panics
    /// If `mode` is out of range.
    #[track_caller]
    pub fn b2(&self, mode: usize) -> &Mat<f64> {
        &self.b2[mode]
    }

    /// One step of eq. (2) with the delay of `mode`.
    ///
    /// # Panics
    /// If `mode` is out of range or a vector has the wrong length.
    #[track_caller]
    pub fn step(
        &self,
        mode: usize,
        x: ColRef<'_, f64>,
        u_prev: ColRef<'_, f64>,
        u: ColRef<'_, f64>,
        w: ColRef<'_, f64>,
    ) -> Col<f64> {
        assert!(mode < self.modes(), "mode {mode} out of range");
        assert_eq!(x.nrows(), self.a.nrows(), "x has the wrong length");
        assert_eq!(w.nrows(), self.a.nrows(), "w has the wrong length");
        assert_eq!(u.nrows(), self.b2[mode].ncols(), "u has the wrong length");
        assert_eq!(u_prev.nrows(), self.b1[mode].ncols(), "u_prev has the wrong length");
        &self.a * x + &self.b1[mode] * u_prev + &self.b2[mode] * u + w
    }
}

#[cfg(test)]
mod tests;
