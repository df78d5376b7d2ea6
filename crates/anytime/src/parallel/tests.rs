use super::*;

#[test]
fn rayon_is_chosen_only_when_it_saves_the_margin() {
    let us = Duration::from_micros;
    assert_eq!(Calibration::new(us(100), us(60), 9, 2).choice, Parallelism::Rayon);
    assert_eq!(Calibration::new(us(100), us(96), 9, 2).choice, Parallelism::Sequential);
    assert_eq!(Calibration::new(us(100), us(140), 9, 2).choice, Parallelism::Sequential);
    // One thread: rayon cannot pay, whatever the noise measured.
    assert_eq!(Calibration::new(us(100), us(50), 9, 1).choice, Parallelism::Sequential);
    assert!((Calibration::new(us(100), us(50), 9, 2).speedup() - 2.0).abs() < 1e-12);
    let mut v = vec![us(5), us(1), us(3)];
    assert_eq!(median(&mut v), us(3));
    assert_eq!(median(&mut []), Duration::ZERO);
}
