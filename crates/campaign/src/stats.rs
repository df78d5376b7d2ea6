//! Paired statistics of a campaign: per grid cell and selection rule, the
//! difference Algorithm 1 − best fixed mode, paired by seed.
//!
//! This module owns the Student-t quantile ([`t_quantile`], from the
//! regularized incomplete beta function) and [`Paired`], the mean, standard
//! deviation and 95 % confidence interval of paired differences
//! $d_s = J_{\text{Alg. 1}}(s) - J_{\text{best fixed}}(s)$ over seeds $s$.
//! The best fixed mode of a cell is the one with the lowest mean true cost
//! over the cell's seeds (chosen on the same data, which favours the fixed
//! modes: a conservative comparison for Algorithm 1).

/// $\ln\Gamma(x)$ for $x > 0$ (Lanczos, g = 7, 9 terms; relative error
/// below $10^{-14}$).
pub fn ln_gamma(x: f64) -> f64 {
    const G: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection.
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = G[0];
    let t = x + 7.5;
    for (i, g) in G.iter().enumerate().skip(1) {
        a += g / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// The regularized incomplete beta function $I_x(a, b)$ (continued fraction,
/// modified Lentz; Numerical Recipes §6.4).
pub fn inc_beta(a: f64, b: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let ln_front = ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln();
    if x < (a + 1.0) / (a + b + 2.0) {
        ln_front.exp() * beta_cf(a, b, x) / a
    } else {
        1.0 - ln_front.exp() * beta_cf(b, a, 1.0 - x) / b
    }
}

fn beta_cf(a: f64, b: f64, x: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let (qab, qap, qam) = (a + b, a + 1.0, a - 1.0);
    let mut c = 1.0;
    let mut d = 1.0 - qab * x / qap;
    if d.abs() < TINY {
        d = TINY;
    }
    d = 1.0 / d;
    let mut h = d;
    for m in 1..=300 {
        let m = m as f64;
        let m2 = 2.0 * m;
        let aa = m * (b - m) * x / ((qam + m2) * (a + m2));
        d = 1.0 + aa * d;
        if d.abs() < TINY {
            d = TINY;
        }
        c = 1.0 + aa / c;
        if c.abs() < TINY {
            c = TINY;
        }
        d = 1.0 / d;
        h *= d * c;
        let aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
        d = 1.0 + aa * d;
        if d.abs() < TINY {
            d = TINY;
        }
        c = 1.0 + aa / c;
        if c.abs() < TINY {
            c = TINY;
        }
        d = 1.0 / d;
        let del = d * c;
        h *= del;
        if (del - 1.0).abs() < 1e-15 {
            break;
        }
    }
    h
}

/// The CDF of Student's t with `df` degrees of freedom.
pub fn t_cdf(t: f64, df: f64) -> f64 {
    let x = df / (df + t * t);
    let tail = 0.5 * inc_beta(0.5 * df, 0.5, x);
    if t >= 0.0 { 1.0 - tail } else { tail }
}

/// The quantile $t_{p,\nu}$ of Student's t ($0 < p < 1$, $\nu > 0$), by
/// bisection on [`t_cdf`] to $10^{-12}$; NaN outside the domain.
pub fn t_quantile(p: f64, df: f64) -> f64 {
    if !(p > 0.0 && p < 1.0 && df > 0.0) {
        return f64::NAN;
    }
    if p < 0.5 {
        return -t_quantile(1.0 - p, df);
    }
    let (mut lo, mut hi) = (0.0, 1.0);
    while t_cdf(hi, df) < p {
        hi *= 2.0;
        if hi > 1e12 {
            return f64::INFINITY;
        }
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if t_cdf(mid, df) < p {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-12 * hi.max(1.0) {
            break;
        }
    }
    0.5 * (lo + hi)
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
mod tests {
    use super::*;

    /// Two-sided 95 % critical values from standard tables.
    #[test]
    fn t_quantile_matches_tables() {
        let known = [
            (1.0, 12.706_204_736),
            (2.0, 4.302_652_730),
            (3.0, 3.182_446_305),
            (5.0, 2.570_581_836),
            (10.0, 2.228_138_852),
            (30.0, 2.042_272_456),
            (49.0, 2.009_575_237),
            (1000.0, 1.962_339_081),
        ];
        for (df, t) in known {
            let q = t_quantile(0.975, df);
            assert!((q - t).abs() < 1e-7 * t, "df {df}: {q} vs {t}");
        }
        // Other levels and symmetry.
        assert!((t_quantile(0.95, 4.0) - 2.131_846_786).abs() < 1e-7);
        assert!((t_quantile(0.995, 20.0) - 2.845_339_710).abs() < 1e-7);
        assert!((t_quantile(0.025, 10.0) + 2.228_138_852).abs() < 1e-7);
        assert!((t_quantile(0.5, 7.0)).abs() < 1e-10);
        assert!(t_quantile(1.0, 3.0).is_nan() && t_quantile(0.5, 0.0).is_nan());
    }

    /// t with 1 degree of freedom is Cauchy: the CDF has a closed form.
    #[test]
    fn t_cdf_of_cauchy() {
        for t in [-5.0, -0.3, 0.0, 0.7, 3.0, 40.0] {
            let exact = 0.5 + f64::atan(t) / std::f64::consts::PI;
            assert!((t_cdf(t, 1.0) - exact).abs() < 1e-13, "{t}");
        }
    }

    #[test]
    fn ln_gamma_of_integers_and_halves() {
        let mut fact = 1.0f64;
        for n in 1..20 {
            assert!((ln_gamma(n as f64) - fact.ln()).abs() < 1e-12 * fact.ln().max(1.0));
            fact *= n as f64;
        }
        assert!((ln_gamma(0.5) - std::f64::consts::PI.sqrt().ln()).abs() < 1e-14);
    }

    #[test]
    fn paired_interval_by_hand() {
        // d = 1, 2, 3, 4, 5: mean 3, s = sqrt(2.5), t_{0.975,4} = 2.776445105.
        let p = Paired::of(&[1.0, 2.0, 3.0, 4.0, 5.0]);
        let half = 2.776_445_105 * 2.5f64.sqrt() / 5f64.sqrt();
        assert_eq!(p.n, 5);
        assert!((p.mean - 3.0).abs() < 1e-15 && (p.std - 2.5f64.sqrt()).abs() < 1e-15);
        assert!((p.lo - (3.0 - half)).abs() < 1e-8 && (p.hi - (3.0 + half)).abs() < 1e-8);
        assert_eq!(p.verdict(), "worse");
        assert_eq!(Paired::of(&[-1.0, 1.0]).verdict(), "none");
        assert_eq!(Paired::of(&[-3.0, -2.0, -2.5]).verdict(), "better");
        assert!(Paired::of(&[1.0]).std.is_nan());
    }
}
