use super::*;
use faer::col;

fn round_trip<T: Serialize + for<'de> Deserialize<'de>>(v: &T) -> T {
    serde_json::from_str(&serde_json::to_string(v).unwrap()).unwrap()
}

#[test]
fn sets_round_trip_bit_for_bit() {
    let p = Polytope::new(faer::mat![[3.0, 1.0], [-1.0, 0.3]], col![1.0, 0.7]).unwrap();
    let q = round_trip(&p);
    assert_eq!(MatData::from(q.a()), MatData::from(p.a()));
    assert_eq!(q.b(), p.b());
    let b = Ball::new(Norm::Two, col![0.1, -0.2], 0.3).unwrap();
    assert_eq!(round_trip(&b), b);
    let h = Hyperrectangle::new(col![0.0, 1.0], col![0.5, 0.25]).unwrap();
    assert_eq!(round_trip(&h), h);
    let v = VPolytope::new(faer::mat![[0.0, 1.0], [1.0, 0.0]]).unwrap();
    assert_eq!(round_trip(&v), v);
    assert_eq!(round_trip(&Tol::DEFAULT), Tol::DEFAULT);
}

#[test]
fn bad_data_is_an_error() {
    // JSON writes each f64 as its 8 bytes (little-endian).
    let bytes = |v: &[f64]| -> String {
        let b: Vec<String> =
            v.iter().flat_map(|x| x.to_le_bytes()).map(|b| b.to_string()).collect();
        format!("[{}]", b.join(","))
    };
    let poly = |n: u64, a: &[f64], b: &[f64]| {
        format!(r#"{{"a":{{"nrows":{n},"ncols":1,"entries":{}}},"b":{}}}"#, bytes(a), bytes(b))
    };
    assert!(serde_json::from_str::<Polytope>(&poly(1, &[1.0], &[1.0])).is_ok());
    assert!(serde_json::from_str::<Polytope>(&poly(2, &[1.0], &[1.0, 1.0])).is_err());
    assert!(serde_json::from_str::<Polytope>(&poly(1, &[1.0], &[1.0, 1.0])).is_err());
    assert!(serde_json::from_str::<Polytope>(&poly(1, &[0.0], &[1.0])).is_err());
    assert!(serde_json::from_str::<Polytope>(&poly(1, &[0.5], &[1.0])).is_err(), "not normalized");
    assert!(serde_json::from_str::<Polytope>(&poly(1, &[f64::NAN], &[1.0])).is_err());
    let seven =
        r#"{"a":{"nrows":1,"ncols":1,"entries":[0,0,0,0,0,0,240]},"b":[0,0,0,0,0,0,240,63]}"#;
    assert!(serde_json::from_str::<Polytope>(seven).is_err(), "7 bytes are no f64");
    let huge = MatData { nrows: u64::MAX, ncols: 2, entries: vec![] };
    assert!(Mat::<f64>::try_from(huge).is_err());
    assert!(
        serde_json::from_str::<Ball>(r#"{"norm":"Inf","center":[0.0],"radius":-1.0}"#).is_err()
    );
}
