use super::*;

fn line(i: usize) -> CellRow {
    let k = i * 100;
    CellRow {
        cell: k + 1,
        alpha: k as f64 + 0.5,
        eps_scale: k as f64 + 0.25,
        eps: format!("{k};3"),
        delay: format!("{k};4"),
        horizon: k + 5,
        estimator: format!("est{k}"),
        x0: format!("{k};6"),
        initial_mode: k + 7,
        rule: format!("anytime:r{k}"),
        runs: k + 8,
        pairs: k + 9,
        best_fixed: format!("fixed-mode-{k}"),
        best_fixed_mean: k as f64 + 10.5,
        rule_mean: k as f64 + 11.5,
        diff_mean: k as f64 + 12.5,
        diff_std: k as f64 + 13.5,
        diff_lo: k as f64 + 14.5,
        diff_hi: k as f64 + 15.5,
        rel_mean: k as f64 + 16.5,
        rel_lo: k as f64 + 17.5,
        rel_hi: k as f64 + 18.5,
        verdict: format!("v{k}"),
        mode_usage: format!("{k}/19"),
        switches_mean: k as f64 + 20.5,
        violations: k + 21,
        infeasible_steps: k as u64 + 22,
        fallbacks: k as u64 + 23,
    }
}

/// The header is the names of [`COLUMNS`], and every column reads back into
/// the field of [`CellRow`] of its name.
#[test]
fn every_column_reads_back_into_its_field() {
    let names: Vec<&str> = COLUMNS.iter().map(|c| c.name).collect();
    assert_eq!(CELLS_HEADER, names.join(","));
    let lines = [line(0), line(1)];
    let bytes = columns::csv_bytes(&COLUMNS, &lines, true).unwrap();
    let mut r = csv::Reader::from_reader(bytes.as_slice());
    let back: Vec<CellRow> = r.deserialize().collect::<Result<_, _>>().unwrap();
    assert_eq!(back, lines);
}

/// docs/campaigns.md lists the columns of `cells.csv` as they are declared,
/// and the `cells.csv` files kept in docs/campaigns/ have their header.
#[test]
fn the_docs_list_the_columns() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let doc = std::fs::read_to_string(root.join("docs/campaigns.md")).unwrap();
    let listed = crate::columns::tests::documented(
        &doc,
        "`cells.csv`: per cell and rule, the paired statistics below",
    );
    let declared: Vec<&str> = COLUMNS.iter().map(|c| c.name).collect();
    assert_eq!(listed, declared, "docs/campaigns.md lists other columns than cells::COLUMNS");
    let mut kept = 0;
    for e in std::fs::read_dir(root.join("docs/campaigns")).unwrap() {
        let p = e.unwrap().path();
        if p.to_string_lossy().ends_with(".cells.csv") {
            let text = std::fs::read_to_string(&p).unwrap();
            assert_eq!(text.lines().next(), Some(CELLS_HEADER), "{}", p.display());
            kept += 1;
        }
    }
    assert!(kept > 0);
}
