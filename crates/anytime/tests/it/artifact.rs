//! The tables artifact: a round trip decides bit for bit, and every kind of
//! damage to a file is its own clear error (never a panic).

use super::{double_integrator, modes};
use anytime::artifact::{FORMAT_VERSION, HEADER_LEN};
use anytime::{
    ArtifactError, Controller, ControllerOptions, Mode, Step, Tables, TablesOptions,
    problem_fingerprint,
};
use faer::{Col, col};
use std::sync::Arc;
use testkit::Lcg;

fn built() -> Tables {
    // The last mode (ε = 0.5) is excluded: exclusions round-trip too.
    let mut m = modes();
    m.push(Mode::new(0.01, 0.5, 0.0));
    Tables::build(&double_integrator(), &m, &TablesOptions::default()).unwrap()
}

/// One closed loop of `steps` steps on the delayed double integrator, with
/// deterministic errors within ε of the mode in force and a missing
/// estimate every 17th step: every decision's bits.
fn run(c: &mut Controller, steps: usize) -> Vec<(usize, Vec<u64>, Vec<u64>, bool)> {
    let mut rng = Lcg(3);
    let tables = c.tables().clone();
    let mut x = col![3.5, 0.0];
    let mut u_prev = Col::<f64>::zeros(1);
    let mut out = Step::empty();
    let mut trace = Vec::new();
    for k in 0..steps {
        let mode = c.current_mode();
        let eps = tables.modes()[mode].eps;
        if k % 17 == 16 {
            c.step_missing_into(&mut out);
        } else {
            let x_hat = Col::from_fn(2, |i| x[i] + eps * rng.uniform(-1.0, 1.0));
            c.step_into(x_hat.as_ref(), &mut out);
        }
        let u = out.decision.input().unwrap_or(&u_prev).clone();
        let d = tables.mode_data(mode).or_else(|| tables.mode_data(0)).unwrap().delayed();
        let next = &d.a * &x + &d.b1 * &u_prev + &d.b2 * &u;
        let costs = out.modes.iter().flat_map(|m| [m.cost.to_bits(), m.total.to_bits()]).collect();
        let next_mode = out.decision.mode().unwrap_or(usize::MAX);
        trace.push((next_mode, u.iter().map(|v| v.to_bits()).collect(), costs, out.fallback));
        x = next;
        u_prev = u;
    }
    trace
}

#[test]
fn loaded_tables_decide_bit_for_bit_as_built_ones() {
    {
        let t = built();
        let bytes = t.to_bytes().unwrap();
        let fp = problem_fingerprint(t.config(), t.modes()).unwrap();
        let loaded = Tables::from_bytes(&bytes, Some(&fp)).unwrap();
        // The bytes are a fixed point: nothing is lost or recomputed.
        assert_eq!(loaded.to_bytes().unwrap(), bytes);
        assert_eq!(loaded.excluded(), t.excluded());
        let (t, loaded) = (Arc::new(t), Arc::new(loaded));
        let opts = ControllerOptions::default().with_alpha(3.0);
        let mut a = Controller::new(t.clone(), opts.clone()).unwrap();
        let mut b = Controller::new(loaded.clone(), opts.clone()).unwrap();
        let ta = run(&mut a, 150);
        assert!(ta.iter().any(|s| s.0 != ta[0].0), "the loop should switch modes");
        assert_eq!(ta, run(&mut b, 150), "Algorithm 1");
        for m in 0..3 {
            let mut a = Controller::fixed_mode(t.clone(), m, opts.clone()).unwrap();
            let mut b = Controller::fixed_mode(loaded.clone(), m, opts.clone()).unwrap();
            assert_eq!(run(&mut a, 60), run(&mut b, 60), "fixed mode {m}");
        }
    }
}

/// Two builds of the same problem write the same bytes (no wall-clock time
/// or other run-dependent datum is stored).
#[test]
fn equal_tables_are_equal_bytes() {
    assert!(built().to_bytes().unwrap() == built().to_bytes().unwrap());
}

fn kind(e: &ArtifactError) -> &'static str {
    match e {
        ArtifactError::TooShort { .. } => "short",
        ArtifactError::BadMagic { .. } => "magic",
        ArtifactError::Version { .. } => "version",
        ArtifactError::Length { .. } => "length",
        ArtifactError::Checksum { .. } => "checksum",
        ArtifactError::Decode(_) => "decode",
        ArtifactError::Invalid(_) => "invalid",
        ArtifactError::Fingerprint { .. } => "fingerprint",
        _ => "other",
    }
}

fn with_checksum(mut bytes: Vec<u8>) -> Vec<u8> {
    let sum = crc32fast::hash(&bytes[HEADER_LEN..]);
    bytes[12..16].copy_from_slice(&sum.to_le_bytes());
    bytes
}

#[test]
fn every_kind_of_damage_is_its_own_clear_error() {
    let t = built();
    let good = t.to_bytes().unwrap();
    let err = |b: &[u8]| Tables::from_bytes(b, None).map(|_| ()).unwrap_err();
    // Truncated: inside the header, then inside the payload.
    for len in [0, 7, HEADER_LEN - 1] {
        assert_eq!(kind(&err(&good[..len])), "short", "{len}");
    }
    for len in [HEADER_LEN, HEADER_LEN + 1, good.len() / 2, good.len() - 1] {
        assert_eq!(kind(&err(&good[..len])), "length", "{len}");
    }
    let mut padded = good.clone();
    padded.push(0);
    assert_eq!(kind(&err(&padded)), "length");
    // Wrong magic.
    let mut b = good.clone();
    b[0] = b'X';
    let e = err(&b);
    assert_eq!(kind(&e), "magic");
    assert!(e.to_string().contains("not an anytime-rmpc tables file"), "{e}");
    // A newer and an older version.
    for (v, word) in [(FORMAT_VERSION + 1, "newer"), (FORMAT_VERSION - 1, "older")] {
        let mut b = good.clone();
        b[8..12].copy_from_slice(&v.to_le_bytes());
        let e = err(&b);
        assert_eq!(kind(&e), "version");
        assert!(e.to_string().contains(word) && e.to_string().contains("rmpc build"), "{e}");
        // Both versions are named (a version 1 file, which held the products,
        // is refused this way).
        let (found, ours) = (format!("version {v}"), format!("version {FORMAT_VERSION}"));
        assert!(e.to_string().contains(&found) && e.to_string().contains(&ours), "{e}");
    }
    // Another problem's fingerprint, asked for by the caller.
    let mut other = modes();
    other[0].eps *= 2.0;
    let fp = problem_fingerprint(t.config(), &other).unwrap();
    let e = Tables::from_bytes(&good, Some(&fp)).map(|_| ()).unwrap_err();
    assert_eq!(kind(&e), "fingerprint");
    // A header fingerprint that is not the payload's problem.
    let mut b = good.clone();
    b[30] ^= 1;
    assert_eq!(kind(&err(&b)), "invalid");
    // Flipped bits anywhere in the payload: the checksum catches every one.
    let mut rng = Lcg(2026);
    for _ in 0..300 {
        let mut b = good.clone();
        let at = HEADER_LEN + (rng.next_f64() * (good.len() - HEADER_LEN) as f64) as usize;
        b[at.min(good.len() - 1)] ^= 1 << ((rng.next_f64() * 8.0) as u32 % 8);
        assert_eq!(kind(&err(&b)), "checksum");
    }
}

/// Damage behind a recomputed checksum (a file edited on purpose, or a
/// writer's bug): the decoder and the consistency checks answer, and tables
/// that pass them can be stepped without a panic.
#[test]
fn damage_behind_a_valid_checksum_never_panics() {
    let good = built().to_bytes().unwrap();
    let mut rng = Lcg(99);
    let mut seen = std::collections::BTreeMap::<&str, usize>::new();
    for i in 0..400 {
        let mut b = good.clone();
        let n = 1 + i % 4;
        for _ in 0..n {
            let at = HEADER_LEN + (rng.next_f64() * (good.len() - HEADER_LEN) as f64) as usize;
            let at = at.min(good.len() - 1);
            b[at] = if i % 2 == 0 { b[at] ^ 0x80 } else { (rng.next_f64() * 256.0) as u8 };
        }
        if i % 5 == 0 {
            let cut = HEADER_LEN + (rng.next_f64() * (good.len() - HEADER_LEN) as f64) as usize;
            b.truncate(cut);
            let len = (b.len() - HEADER_LEN) as u64;
            b[16..24].copy_from_slice(&len.to_le_bytes());
        }
        match Tables::from_bytes(&with_checksum(b), None) {
            Ok(t) => {
                *seen.entry("ok").or_default() += 1;
                if let Ok(mut c) = Controller::new(Arc::new(t), ControllerOptions::default()) {
                    let mut out = Step::empty();
                    c.step_into(col![1.0, 0.0].as_ref(), &mut out);
                    c.step_missing_into(&mut out);
                }
            }
            Err(e) => {
                assert!(!e.to_string().is_empty());
                *seen.entry(kind(&e)).or_default() += 1;
            }
        }
    }
    assert!(
        seen.get("decode").copied().unwrap_or(0) + seen.get("invalid").copied().unwrap_or(0) > 0,
        "{seen:?}"
    );
}

/// Issue 28 item 1: modes with error shapes of their own (a box from radii,
/// a weighted ball) round-trip through the file with their shapes, and the
/// shapes enter the fingerprint; a ball shape is encoded as the norm it
/// generalizes (the serialized form of the paper's modes is unchanged).
#[test]
fn error_shapes_round_trip_and_enter_the_fingerprint() {
    let cfg = double_integrator();
    let weighted = mpc::ErrorShape::Weighted { norm: polytope::Norm::Two, weights: vec![0.5, 1.0] };
    let m = vec![
        Mode::with_radii(0.05, &[0.002, 0.01], 0.5).unwrap(),
        Mode::new(0.02, 0.01, 0.2).with_shape(weighted),
        Mode::new(0.005, 0.02, 0.05),
    ];
    let tables = Tables::build(&cfg, &m, &TablesOptions::default()).unwrap();
    let bytes = tables.to_bytes().unwrap();
    let back = Tables::from_bytes(&bytes, Some(&tables.fingerprint().unwrap())).unwrap();
    assert_eq!(back.modes(), &m[..]);
    assert_eq!(back.to_bytes().unwrap(), bytes);
    let plain: Vec<Mode> = m.iter().map(|x| Mode::new(x.delay, x.eps, x.penalty)).collect();
    assert_ne!(problem_fingerprint(&cfg, &plain).unwrap(), tables.fingerprint().unwrap());
    // Loaded tables decide bit for bit as built ones.
    let opts = ControllerOptions::default();
    let mut a = Controller::new(Arc::new(tables), opts.clone()).unwrap();
    let mut b = Controller::new(Arc::new(back), opts).unwrap();
    assert_eq!(run(&mut a, 60), run(&mut b, 60));
    for norm in [polytope::Norm::One, polytope::Norm::Two, polytope::Norm::Inf] {
        assert_eq!(
            postcard::to_stdvec(&mpc::ErrorShape::Ball(norm)).unwrap(),
            postcard::to_stdvec(&norm).unwrap()
        );
    }
    // A shape of the wrong dimension is refused with the mode's number.
    let bad = [Mode::new(0.02, 0.01, 0.0).with_shape(mpc::ErrorShape::Box(vec![1.0; 3]))];
    let e = Tables::build(&cfg, &bad, &TablesOptions::default()).unwrap_err();
    assert!(matches!(e, anytime::Error::BadErrorShape { index: 0, .. }), "{e}");
}
