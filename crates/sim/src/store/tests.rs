use super::*;
use mpc::TerminalSet;
use polytope::Polytope;

#[test]
fn shipped_bundle_is_well_formed_and_round_trips_bit_for_bit() {
    let sets = shipped().unwrap();
    assert_eq!(sets.len(), 3);
    let again = decode_bundle(&encode_bundle(sets)).unwrap();
    assert_eq!(&again, sets);
    for s in sets.values() {
        assert_eq!(&decode(&encode(s)).unwrap(), s);
        // The set a build uses: one normalization, the same bits
        // whichever store the record came from.
        let a = s.to_terminal_set().unwrap();
        let b = decode(&encode(s)).unwrap().to_terminal_set().unwrap();
        assert_eq!(a, b);
    }
}

#[test]
fn malformed_text_names_the_line() {
    let sets = shipped().unwrap();
    let text = encode(sets.values().next().unwrap());
    let broken = text.replacen("shape ", "shap ", 1);
    assert_eq!(decode(&broken).unwrap_err().line, 6);
    let short: String = text.lines().take(8).map(|l| format!("{l}\n")).collect();
    assert!(decode(&short).unwrap_err().reason.contains("missing row"));
    assert_eq!(decode_bundle("nonsense\n").unwrap_err().line, 1);
    let lines: Vec<&str> = text.lines().collect();
    let zero = lines[..6].join("\n") + "\n0.0 0.0 0.0 0.0 0.0 0.0 1.0\n";
    let e = decode(&zero).unwrap_err();
    assert!(e.line == 7 && e.reason.contains("zero row"), "{e}");
    let nan = lines[..6].join("\n") + "\nNaN 0.0 0.0 0.0 0.0 0.0 1.0\n";
    assert!(decode(&nan).unwrap_err().reason.contains("not finite"));
}

/// A set whose rows are not exactly unit (as a recursion leaves them,
/// up to round-off) is read back bit for bit: renormalizing it again
/// would move its rows by ulps.
fn record() -> TerminalRecord {
    let set = Polytope::new(
        faer::mat![[1.0, 0.3, 0.0], [-1.0, 0.0, 0.2], [0.0, 1.0 / 3.0, -1.0], [0.0, -1.0, 0.0]],
        faer::col![0.1, 2.0 / 7.0, 1e-17, 3.0],
    )
    .unwrap();
    let t = TerminalSet {
        facets: set.nrows(),
        set,
        method: TerminalMethod::InsideOutGrowth { converged: false },
        iterations: 17,
        elapsed: Duration::from_millis(1234),
        verified: Some(-3.5e-9),
        structure: None,
    };
    TerminalRecord::of(&t)
}

#[test]
fn file_store_round_trips() {
    let dir = tempfile::tempdir().unwrap();
    let store = FileStore::new(dir.path());
    let t = record();
    let key = TerminalKey("abc123".into());
    assert!(store.load(&key).is_none());
    store.store(&key, &t);
    assert_eq!(store.load(&key).unwrap(), t);
    // A corrupted file is a miss, not an error.
    std::fs::write(dir.path().join("abc123.cset"), "garbage").unwrap();
    assert!(store.load(&key).is_none());
}

#[test]
fn file_store_round_trips_and_reports_write_errors() {
    let dir = tempfile::tempdir().unwrap();
    let store = FileStore::new(dir.path());
    let (key, set) = shipped().unwrap().iter().next().unwrap();
    store.try_store(key, set).unwrap();
    assert_eq!(&store.load(key).unwrap(), set);
    let blocked = FileStore::new("/proc/version/cannot-be-a-folder");
    assert!(blocked.try_store(key, set).is_err());
}
