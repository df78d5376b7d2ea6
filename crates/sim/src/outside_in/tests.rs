//! The resumable outside-in job on the braking cart (outside-in converges
//! there in about 22 iterations): a job run in pieces ends where one run
//! ends, with the same bytes, and the checkpoint guards its problem.

use std::path::Path;

use mpc::TerminalChoice;

use super::*;
use crate::Scenario;
use crate::study::{build_tables, mode_data, one_mode, outer_bound};

fn braking_tables(horizon: usize) -> anytime::Tables {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../campaigns/braking.toml");
    let s = Scenario::resolve(path.to_str().unwrap(), None).unwrap();
    let exp = one_mode(&s, horizon).unwrap();
    build_tables(&exp, TerminalChoice::MaxRpiLqr, false, None).unwrap()
}

#[test]
fn a_job_run_in_pieces_ends_where_one_run_ends() {
    let tables = braking_tables(5);
    let data = mode_data(&tables).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let (whole, pieces) = (tmp.path().join("whole.txt"), tmp.path().join("pieces.txt"));
    let mut log = Vec::new();
    let all = run(data, &whole, false, Duration::from_secs(600), &mut |i| log.push(*i)).unwrap();
    assert!(all.converged, "braking converges within the budget");
    assert!(all.margin.is_some_and(|m| m >= -data.tol().abs), "{:?}", all.margin);
    // Iterations are counted one by one, the facets and cuts of each logged.
    let ks: Vec<usize> = log.iter().map(|i| i.iteration).collect();
    assert_eq!(ks, (1..=all.iterations).collect::<Vec<_>>());
    assert!(log.last().is_some_and(|i| i.facets == all.set.nrows()));
    // The same job with a zero budget: one iteration per run, resumed.
    let mut runs = 0;
    let mut last = run(data, &pieces, false, Duration::ZERO, &mut |_| {}).unwrap();
    while !last.converged {
        runs += 1;
        assert!(runs < 200, "no progress");
        last = run(data, &pieces, true, Duration::ZERO, &mut |_| {}).unwrap();
    }
    assert_eq!(last.iterations, all.iterations);
    assert_eq!(runs + 1, all.iterations);
    let same = std::fs::read(&whole).unwrap() == std::fs::read(&pieces).unwrap();
    assert!(same, "the checkpoints of the two jobs differ");
    // Resuming a finished job does nothing more and verifies C∞ again.
    let again = run(data, &pieces, true, Duration::ZERO, &mut |_| panic!("no iteration")).unwrap();
    assert!(again.converged && again.margin.is_some());
    // C∞ of the job is the one of a direct outside-in run.
    let direct = outer_bound(data, Duration::from_secs(600), 10_000).unwrap();
    assert!(direct.converged);
    assert!(direct.set.approx_eq(&all.set, data.tol().scaled(100.0)).unwrap());
}

#[test]
fn a_checkpoint_is_never_overwritten_nor_resumed_for_another_problem() {
    let (five, ten) = (braking_tables(5), braking_tables(10));
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("ck").join("mode-1.txt");
    run(mode_data(&five).unwrap(), &p, false, Duration::ZERO, &mut |_| {}).unwrap();
    let before = std::fs::read_to_string(&p).unwrap();
    let e = run(mode_data(&five).unwrap(), &p, false, Duration::ZERO, &mut |_| {}).unwrap_err();
    assert!(e.to_string().contains("exists: resume it"), "{e}");
    let e = run(mode_data(&ten).unwrap(), &p, true, Duration::ZERO, &mut |_| {}).unwrap_err();
    assert!(
        e.to_string().contains("another problem") && e.to_string().contains("mode-1.txt"),
        "{e}"
    );
    assert_eq!(std::fs::read_to_string(&p).unwrap(), before, "nothing lost");
    // A damaged file names its line.
    std::fs::write(&p, before.replacen("iteration 1", "iteration one", 1)).unwrap();
    let e = run(mode_data(&five).unwrap(), &p, true, Duration::ZERO, &mut |_| {}).unwrap_err();
    assert!(e.to_string().contains("line 3: bad count"), "{e}");
    // The text form reads back bit for bit.
    let cp = Checkpoint::from_text(&before, &p).unwrap();
    assert_eq!(cp.to_text(), before);
}
