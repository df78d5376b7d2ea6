use super::*;
use crate::Scenario;

#[test]
fn a_file_error_names_the_file_and_the_damage() {
    let exp = Scenario::resolve("paper-scaled", None).unwrap().prepare().unwrap();
    let tables = exp.build_tables(None, None).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("sub").join("robot.rmpc");
    tables.save(&path).unwrap();
    // Round trip through the file, for this experiment's problem.
    let loaded = exp.load_tables(&path).unwrap();
    assert_eq!(loaded.to_bytes().unwrap(), tables.to_bytes().unwrap());
    // The file holds factors, not products: at most 12 MiB for the case
    // study (the version-1 file with Gram matrices took 82.6 MiB, 24.6
    // MiB without), less than one dense copy of its constraint matrices.
    let bytes = std::fs::metadata(&path).unwrap().len() as usize;
    assert!(bytes <= 12 << 20, "{bytes} bytes");
    let modes = tables.modes().len();
    let dense: usize = (0..modes)
        .flat_map(|c| (0..modes).map(move |t| (c, t)))
        .filter_map(|(c, t)| tables.qp(c, t))
        .map(|qp| qp.nrows() * qp.nvars() * 8)
        .sum();
    assert!(bytes < dense, "{bytes} bytes against {dense} for the constraint matrices");
    // paper-scaled-cost differs from paper-scaled by α only, a
    // closed-loop setting: the same problem, the same tables.
    let same = Scenario::resolve("paper-scaled-cost", None).unwrap().prepare().unwrap();
    assert_eq!(same.fingerprint().unwrap(), exp.fingerprint().unwrap());
    same.load_tables(&path).unwrap();
    // Another scenario's problem (the paper's ε).
    let other = Scenario::resolve("paper", None).unwrap().prepare().unwrap();
    let msg = anytime::error_chain(&other.load_tables(&path).unwrap_err());
    assert!(msg.contains("robot.rmpc") && msg.contains("another problem"), "{msg}");
    // Truncated.
    let mut bytes = std::fs::read(&path).unwrap();
    bytes.truncate(bytes.len() - 3);
    std::fs::write(&path, &bytes).unwrap();
    let msg = anytime::error_chain(&exp.load_tables(&path).unwrap_err());
    assert!(msg.contains("robot.rmpc") && msg.contains("truncated"), "{msg}");
    let e = Tables::load(dir.path().join("missing.rmpc"), None).map(|_| ()).unwrap_err();
    assert!(matches!(e, ArtifactError::Io { .. }) && e.to_string().contains("missing.rmpc"));
}
