use super::*;

/// Every cause appears once in the printed chain (before, "mode 0: the
/// constraint set is unbounded" was printed twice, and I/O causes too).
#[test]
fn error_chains_print_each_cause_once() {
    let inner = mpc::Error::ZeroHorizon;
    let e = Error::from(anytime::Error::Mpc { mode: 0, source: inner.clone() });
    assert_eq!(anytime::error_chain(&e), format!("controller: mode 1: offline data: {inner}"));
    let io = std::io::Error::new(std::io::ErrorKind::AlreadyExists, "File exists");
    let e = Error::from(OutputError::Io { path: "out/x.csv".into(), source: io });
    let c = anytime::error_chain(&e);
    assert_eq!(c.matches("File exists").count(), 1, "{c}");
    assert!(c.ends_with(": File exists") && c.contains("out/x.csv"), "{c}");
}
