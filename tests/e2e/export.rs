//! `rmpc sets --json` carries what another tool needs to rebuild the
//! problems: per mode the discretization of eq. (2), the expanded model of
//! eq. (8), the gain and the terminal set as an H-representation, equal to
//! the offline tables the controller uses.

use std::sync::Arc;

use clap::Parser;
use cli::{Cli, run};
use sim::Scenario;
use sim::offline::OfflineReport;
use sim::simulate::build_tables;

use crate::common::offline;

fn rows(m: faer::MatRef<'_, f64>) -> Vec<Vec<f64>> {
    (0..m.nrows()).map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect()).collect()
}

#[test]
fn sets_json_exports_models_gain_and_terminal_sets() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let path = dir.join("sets.json");
    let cli = Cli::try_parse_from(["rmpc", "sets", "--json", path.to_str().unwrap()]).unwrap();
    let mut out = Vec::new();
    run(cli, &mut out).unwrap();
    let report: OfflineReport =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let s = Scenario::builtin("paper-scaled-cost").unwrap();
    let tables = Arc::new(build_tables(&s, offline().store.clone(), None).unwrap());
    assert_eq!(report.modes.len(), 3);
    for (i, m) in report.modes.iter().enumerate() {
        let data = tables.mode_data(i).unwrap();
        let r = m.data.as_ref().unwrap();
        let x = r.export.as_ref().expect("the JSON report carries the export");
        let d = data.delayed();
        assert_eq!(x.a, rows(d.a.as_ref()));
        assert_eq!(x.b1, rows(d.b1.as_ref()));
        assert_eq!(x.b2, rows(d.b2.as_ref()));
        // Independently: eq. (2) for this mode's delay.
        let again =
            tables.config().plant.delayed(tables.config().period, s.modes[i].delay).unwrap();
        assert_eq!(x.b2, rows(again.b2.as_ref()));
        let e = data.expanded();
        assert_eq!((x.a_hat.len(), x.b_hat[0].len(), x.f_hat[0].len()), (6, 2, 4));
        assert_eq!(x.f_hat, rows(e.f_hat.as_ref()));
        assert_eq!(r.gain, rows(data.terminal_gain()));
        let c = &data.terminal().set;
        assert_eq!(x.terminal_h, rows(c.a()));
        assert_eq!(x.terminal_b, c.b().iter().copied().collect::<Vec<_>>());
        assert_eq!(x.terminal_h.len(), r.terminal.facets);
    }
}
