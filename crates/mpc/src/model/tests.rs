use super::*;
use crate::disturbance::discretize_disturbance;
use faer::mat;

fn double_integrator() -> ContinuousLti {
    ContinuousLti::new(
        mat![
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
            [0.0, 0.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, 0.0]
        ],
        mat![[0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
    )
    .unwrap()
}

/// The closed form of case-study.md for several delays, including both ends.
#[test]
fn double_integrator_closed_form() {
    let sys = double_integrator();
    let t = 0.02;
    for &delay in &[0.0, 0.0025, 0.005, 0.01, 0.02] {
        let d = discretize(&sys, t, delay).unwrap();
        for i in 0..2 {
            assert!((d.a[(i, i + 2)] - t).abs() < 1e-15);
            assert!((d.b1[(i, i)] - (t * delay - delay * delay / 2.0)).abs() < 1e-14);
            assert!((d.b1[(i + 2, i)] - delay).abs() < 1e-14);
            assert!((d.b2[(i, i)] - (t - delay).powi(2) / 2.0).abs() < 1e-14);
            assert!((d.b2[(i + 2, i)] - (t - delay)).abs() < 1e-14);
            assert_eq!(d.b1[(i, 1 - i)], 0.0);
        }
        assert_eq!(d.a[(0, 0)], 1.0);
    }
}

#[test]
fn rejects_bad_arguments() {
    let sys = double_integrator();
    assert!(matches!(discretize(&sys, 0.0, 0.0), Err(Error::BadPeriod { .. })));
    assert!(matches!(discretize(&sys, 0.02, 0.03), Err(Error::BadDelay { .. })));
    assert!(matches!(discretize(&sys, 0.02, -1e-9), Err(Error::BadDelay { .. })));
    assert!(matches!(ContinuousLti::new(mat![[0.0, 1.0]], mat![[1.0]]), Err(Error::Shape { .. })));
    assert!(matches!(
        ContinuousLti::new(mat![[f64::NAN]], mat![[1.0]]),
        Err(Error::NonFinite { what: "A_c", .. })
    ));
}

/// A_c = 0: w_k = ∫ w_c, so h_W = T h_{W_c}, exactly.
#[test]
fn disturbance_of_a_pure_integrator_is_exact() {
    use polytope::{Hyperrectangle, Support};
    let sys = ContinuousLti::new(mat![[0.0, 0.0], [0.0, 0.0]], mat![[1.0], [0.0]]).unwrap();
    let wc = Hyperrectangle::new(faer::col![0.1, -0.2], faer::col![1.0, 2.0]).unwrap();
    let w = discretize_disturbance(&sys, 0.5, std::sync::Arc::new(wc.clone()), 3).unwrap();
    for d in [faer::col![1.0, 0.0], faer::col![0.3, -2.0]] {
        let exact = 0.5 * wc.support(d.as_ref()).unwrap();
        assert!((w.support(d.as_ref()).unwrap() - exact).abs() < 1e-14);
    }
}

/// Double integrator, box W_c: the bound is above every realized w_k from
/// piecewise-constant w_c(t) (including bang-bang ones, which attain the
/// support) and converges to the sampled maximum as the intervals refine.
#[test]
fn disturbance_bound_is_sound_and_tight() {
    use polytope::{Hyperrectangle, Support};
    let sys = double_integrator();
    let t = 0.4;
    let r = faer::col![0.0, 0.0, 1.0, 0.5];
    let wc = std::sync::Arc::new(Hyperrectangle::new(faer::Col::zeros(4), r.clone()).unwrap());
    let coarse = discretize_disturbance(&sys, t, wc.clone(), 4).unwrap();
    let fine = discretize_disturbance(&sys, t, wc.clone(), 400).unwrap();
    let dirs = [
        faer::col![1.0, 0.0, 0.0, 0.0],
        faer::col![0.0, 1.0, 0.0, 1.0],
        faer::col![0.7, -0.2, 0.1, 0.0],
    ];
    for d in dirs {
        // The best bang-bang input for direction d: w_c(T − s) = r ⊙ sign(e^{A_cᵀ s} d).
        // For this plant e^{A_c s} = [[I, sI], [0, I]], so (e^{A_cᵀ s} d) = (d_p, s d_p + d_v).
        let steps = 20_000;
        let h = t / steps as f64;
        let mut best = 0.0;
        for i in 0..steps {
            let s = (i as f64 + 0.5) * h;
            for k in 0..2 {
                best += h * r[2 + k] * (s * d[k] + d[2 + k]).abs();
            }
        }
        let hc = coarse.support(d.as_ref()).unwrap();
        let hf = fine.support(d.as_ref()).unwrap();
        assert!(
            hc >= best - 1e-9 && hf >= best - 1e-9,
            "bound below a realizable value: {hc} {hf} < {best}"
        );
        assert!(hf - best < 1e-2 * best.max(1e-12) + 1e-9, "fine bound not tight: {hf} vs {best}");
    }
}

/// A discrete plant equal to the sampling of a continuous one gives, at
/// δ = 0 and δ = T, the same eq. (2) bit for bit; other delays are refused.
#[test]
fn discrete_plant_matches_the_sampled_continuous_one_at_both_ends() {
    let sys = double_integrator();
    let t = 0.02;
    let full = discretize(&sys, t, 0.0).unwrap();
    let disc = DiscreteLti::new(full.a.clone(), full.b2.clone()).unwrap();
    let model = PlantModel::from(disc.clone());
    assert_eq!((model.nx(), model.nu()), (4, 2));
    assert!(model.continuous().is_none());
    for delay in [0.0, t] {
        assert_eq!(model.delayed(t, delay).unwrap(), discretize(&sys, t, delay).unwrap());
    }
    assert!(matches!(disc.delayed(t, 0.005), Err(Error::DiscreteDelay { .. })));
    assert!(matches!(disc.delayed(t, 0.03), Err(Error::BadDelay { .. })));
    assert!(matches!(disc.delayed(0.0, 0.0), Err(Error::BadPeriod { .. })));
    assert!(matches!(DiscreteLti::new(mat![[1.0, 0.0]], mat![[1.0]]), Err(Error::Shape { .. })));
    let cont = PlantModel::from(sys.clone());
    assert_eq!(cont.delayed(t, 0.005).unwrap(), discretize(&sys, t, 0.005).unwrap());
    assert_eq!(cont.continuous(), Some(&sys));
}
