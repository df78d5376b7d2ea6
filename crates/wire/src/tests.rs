use proptest::prelude::*;

#[derive(serde::Serialize, serde::Deserialize, Debug)]
struct Row {
    #[serde(with = "crate::f64s")]
    v: Vec<f64>,
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

proptest! {
    /// Every bit pattern survives postcard and JSON, and postcard writes
    /// exactly the little-endian bytes after the length.
    #[test]
    fn every_bit_pattern_round_trips(raw in prop::collection::vec(any::<u64>(), 0..40)) {
        let v: Vec<f64> = raw.iter().map(|&b| f64::from_bits(b)).collect();
        let row = Row { v };
        let bytes = postcard::to_stdvec(&row).unwrap();
        let tail: Vec<u8> = raw.iter().flat_map(|b| b.to_le_bytes()).collect();
        prop_assert!(bytes.ends_with(&tail));
        let back: Row = postcard::from_bytes(&bytes).unwrap();
        prop_assert_eq!(bits(&back.v), raw.clone());
        let json = serde_json::to_string(&row).unwrap();
        let back: Row = serde_json::from_str(&json).unwrap();
        prop_assert_eq!(bits(&back.v), raw);
    }
}

#[test]
fn a_length_that_is_not_whole_f64s_is_an_error() {
    let e = serde_json::from_str::<Row>(r#"{"v":[0,0,0,0,0,0,240]}"#).unwrap_err();
    assert!(e.to_string().contains("7 bytes are not a whole number of f64"), "{e}");
    assert!(serde_json::from_str::<Row>(r#"{"v":[0,0,0,0,0,0,240,63]}"#).is_ok());
}
