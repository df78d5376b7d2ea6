use super::*;
use parquet::file::reader::{FileReader, SerializedFileReader};

pub(crate) fn sample(run: u64, controller: &str) -> Row {
    Row {
        run,
        cell: run / 2,
        alpha: 100.0,
        eps_scale: 0.1,
        eps: "0.001;0.005".into(),
        delay: "0.01;0.0025".into(),
        horizon: 50,
        estimator: "vertex".into(),
        seed: 7 + run,
        x0: "30;30;0;0".into(),
        initial_mode: 1,
        controller: controller.into(),
        status: Status::Ok,
        steps: 400,
        total_cost: 149_480.012_345_678_9,
        control_cost: 1.0 / 3.0,
        estimation_cost: 5462.5,
        min_state_margin: 1e-13,
        min_input_margin: -0.0,
        infeasible_steps: 0,
        held_steps: 0,
        fallbacks: 1,
        switches: 2,
        mode_steps: "12/388".into(),
        time_s: 0.012,
    }
}

#[test]
fn csv_round_trips_bit_for_bit() {
    let rows = vec![sample(0, "anytime:paper"), sample(1, "fixed-mode-2"), {
        let mut r = sample(2, "fixed-mode-1");
        r.status = Status::InfeasibleAtStart;
        r.total_cost = f64::NAN;
        r
    }];
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let p = dir.join("runs.csv");
    write_csv(&p, &rows).unwrap();
    let back = read_csv(&p).unwrap();
    assert_eq!(back.len(), 3);
    assert_eq!(back[..2], rows[..2]);
    assert!(back[2].total_cost.is_nan() && back[2].status == Status::InfeasibleAtStart);
    // The header is the columns' names, and floats keep their text.
    let text = std::fs::read_to_string(&p).unwrap();
    assert!(text.starts_with(&format!("{HEADER}\n")));
    assert!(text.contains(",100,0.1,0.001;0.005,"), "{text}");
    assert!(text.contains(",NaN,"), "{text}");
    // A line cut short (no newline) is dropped.
    let mut text = std::fs::read_to_string(&p).unwrap();
    text.push_str("3,1,100");
    std::fs::write(&p, text).unwrap();
    assert_eq!(read_csv(&p).unwrap().len(), 3);
    std::fs::write(&p, "a,b\n").unwrap();
    assert!(read_csv(&p).is_err());
}

/// The Parquet file read back with the crate's reader has every row and
/// the same values.
#[test]
fn parquet_reads_back() {
    let rows: Vec<Row> = (0..5).map(|i| sample(i, "anytime:interval")).collect();
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let p = dir.join("runs.parquet");
    write_parquet(&p, &rows).unwrap();
    let reader = SerializedFileReader::new(File::open(&p).unwrap()).unwrap();
    let meta = reader.metadata();
    assert_eq!(meta.file_metadata().num_rows(), 5);
    assert_eq!(meta.file_metadata().schema_descr().num_columns(), COLUMNS.len());
    let mut n = 0;
    for (i, row) in reader.get_row_iter(None).unwrap().enumerate() {
        let row = row.unwrap();
        let text = row.to_string();
        assert!(text.contains(&format!("run: {i}")), "{text}");
        assert!(text.contains("controller: \"anytime:interval\""), "{text}");
        assert!(text.contains("total_cost: 149480.0123456789"), "{text}");
        n += 1;
    }
    assert_eq!(n, 5);
}

/// The header is the names of [`COLUMNS`], and every column reads back into
/// the field of [`Row`] of its name (serde reads by the header's names).
#[test]
fn every_column_reads_back_into_its_field() {
    let names: Vec<&str> = COLUMNS.iter().map(|c| c.name).collect();
    assert_eq!(HEADER, names.join(","));
    let mut names_sorted = names.clone();
    names_sorted.sort_unstable();
    names_sorted.dedup();
    assert_eq!(names_sorted.len(), COLUMNS.len(), "a column is declared twice");
    // Every field different from the others, every status.
    let rows: Vec<Row> = [Status::Ok, Status::Excluded, Status::InfeasibleAtStart]
        .into_iter()
        .enumerate()
        .map(|(i, status)| {
            let k = i as u64 * 100;
            Row {
                run: k + 1,
                cell: k + 2,
                alpha: k as f64 + 0.5,
                eps_scale: k as f64 + 0.25,
                eps: format!("{k};3"),
                delay: format!("{k};4"),
                horizon: k + 5,
                estimator: format!("est{k}"),
                seed: k + 6,
                x0: format!("{k};7"),
                initial_mode: k + 8,
                controller: format!("c{k}"),
                status,
                steps: k + 9,
                total_cost: k as f64 + 10.5,
                control_cost: k as f64 + 11.5,
                estimation_cost: k as f64 + 12.5,
                min_state_margin: k as f64 + 13.5,
                min_input_margin: k as f64 + 14.5,
                infeasible_steps: k + 15,
                held_steps: k + 20,
                fallbacks: k + 16,
                switches: k + 17,
                mode_steps: format!("{k}/18"),
                time_s: k as f64 + 19.5,
            }
        })
        .collect();
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("runs.csv");
    write_csv(&p, &rows).unwrap();
    assert_eq!(read_csv(&p).unwrap(), rows);
    // One line per row, the same as `Row::to_csv` and `append_rows`.
    let text = std::fs::read_to_string(&p).unwrap();
    let lines: Vec<String> = rows.iter().map(|r| r.to_csv().unwrap()).collect();
    assert_eq!(text, format!("{HEADER}\n{}\n", lines.join("\n")));
    let mut appended = Vec::new();
    append_rows(&mut appended, &rows).unwrap();
    assert_eq!(format!("{HEADER}\n{}", String::from_utf8(appended).unwrap()), text);
    // The status column is the text serde reads back.
    for r in &rows {
        assert!(r.to_csv().unwrap().contains(&format!(",{},", r.status)));
    }
}

/// The Parquet schema is the columns, in order, typed by their values.
#[test]
fn parquet_schema_is_the_columns() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("runs.parquet");
    write_parquet(&p, &[sample(0, "fixed-mode-1")]).unwrap();
    let reader = SerializedFileReader::new(File::open(&p).unwrap()).unwrap();
    let schema = reader.metadata().file_metadata().schema_descr_ptr();
    let cols: Vec<(String, parquet::basic::Type)> =
        schema.columns().iter().map(|c| (c.name().to_owned(), c.physical_type())).collect();
    let want: Vec<(String, parquet::basic::Type)> = COLUMNS
        .iter()
        .map(|c| {
            let t = match c.get {
                Get::Int(_) => parquet::basic::Type::INT64,
                Get::Float(_) => parquet::basic::Type::DOUBLE,
                Get::Text(_) => parquet::basic::Type::BYTE_ARRAY,
            };
            (c.name.to_owned(), t)
        })
        .collect();
    assert_eq!(cols, want);
}

/// docs/campaigns.md lists the columns of `runs.csv` as they are declared.
#[test]
fn the_docs_list_the_columns() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let doc = std::fs::read_to_string(root.join("docs/campaigns.md")).unwrap();
    let listed =
        crate::columns::tests::documented(&doc, "`runs.csv` and `runs.parquet`: the tidy table");
    let declared: Vec<&str> = COLUMNS.iter().map(|c| c.name).collect();
    assert_eq!(listed, declared, "docs/campaigns.md lists other columns than table::COLUMNS");
}
