use super::*;

#[test]
fn every_status_has_its_name() {
    for v in 0..=10 {
        // SAFETY: a static C string.
        let name = unsafe { CStr::from_ptr(rmpc_status_name(v)) };
        assert!(
            name.to_str().unwrap().starts_with("RMPC_STATUS_") && name != c"RMPC_STATUS_UNKNOWN"
        );
    }
}
