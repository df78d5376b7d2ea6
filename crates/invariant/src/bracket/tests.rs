//! Unit tests of the bracket.

use super::*;

#[test]
fn wilson_interval_matches_tabulated_values() {
    // 50 of 100: 0.5 ± 0.0962 (Wilson, z = 1.96).
    let v = VolumeRatio::from_counts(50, 100);
    assert!((v.lo - 0.403_8).abs() < 1e-3 && (v.hi - 0.596_2).abs() < 1e-3, "{v:?}");
    // 0 of 20: [0, 0.161].
    let v = VolumeRatio::from_counts(0, 20);
    assert!(v.lo == 0.0 && (v.hi - 0.161_1).abs() < 1e-3, "{v:?}");
}
