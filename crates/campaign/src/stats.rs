//! Paired statistics of a campaign: per grid cell and selection rule, the
//! difference Algorithm 1 − best fixed mode, paired by seed.
//!
//! This module owns [`Paired`] (with the Student-t quantile [`t_quantile`]
//! of the `statrs` crate), the mean, standard
//! deviation and 95 % confidence interval of paired differences
//! $d_s = J_{\text{Alg. 1}}(s) - J_{\text{best fixed}}(s)$ over seeds $s$.
//! The best fixed mode of a cell is the one with the lowest mean true cost
//! over the cell's seeds (chosen on the same data, which favours the fixed
//! modes: a conservative comparison for Algorithm 1).

use statrs::distribution::{ContinuousCDF, StudentsT};

/// The CDF of Student's t with `df` degrees of freedom (statrs).
pub fn t_cdf(t: f64, df: f64) -> f64 {
    match StudentsT::new(0.0, 1.0, df) {
        Ok(d) => d.cdf(t),
        Err(_) => f64::NAN,
    }
}

/// The quantile $t_{p,\nu}$ of Student's t ($0 < p < 1$, $\nu > 0$), from
/// statrs' inverse CDF (the inverse regularized incomplete beta function);
/// NaN outside the domain.
pub fn t_quantile(p: f64, df: f64) -> f64 {
    if !(p > 0.0 && p < 1.0 && df > 0.0) {
        return f64::NAN;
    }
    match StudentsT::new(0.0, 1.0, df) {
        Ok(d) => d.inverse_cdf(p),
        Err(_) => f64::NAN,
    }
}

/// Mean, standard deviation and 95 % interval of paired differences.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Paired {
    /// Number of pairs.
    pub n: usize,
    /// Mean difference.
    pub mean: f64,
    /// Sample standard deviation (n − 1); NaN for n < 2.
    pub std: f64,
    /// Lower end of the 95 % interval $\bar d \pm t_{0.975,n-1} s/\sqrt n$.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl Paired {
    /// The statistics of `d` (NaN entries are not allowed: the caller pairs
    /// only runs that completed).
    pub fn of(d: &[f64]) -> Paired {
        let n = d.len();
        if n == 0 {
            return Paired { n, mean: f64::NAN, std: f64::NAN, lo: f64::NAN, hi: f64::NAN };
        }
        let mean = d.iter().sum::<f64>() / n as f64;
        if n == 1 {
            return Paired { n, mean, std: f64::NAN, lo: f64::NAN, hi: f64::NAN };
        }
        let var = d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        let std = var.sqrt();
        let half = t_quantile(0.975, (n - 1) as f64) * std / (n as f64).sqrt();
        Paired { n, mean, std, lo: mean - half, hi: mean + half }
    }

    /// `better` (interval below 0), `worse` (above 0) or `none` (contains 0
    /// or undefined).
    pub fn verdict(&self) -> &'static str {
        if self.hi < 0.0 {
            "better"
        } else if self.lo > 0.0 {
            "worse"
        } else {
            "none"
        }
    }
}

#[cfg(test)]
mod tests;
