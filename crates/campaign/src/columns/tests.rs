use super::*;

struct T {
    n: u64,
    x: f64,
    s: String,
}

const COLS: [Column<T>; 3] = [
    Column { name: "n", get: Get::Int(|t| t.n) },
    Column { name: "x", get: Get::Float(|t| t.x) },
    Column { name: "label", get: Get::Text(|t| &t.s) },
];

/// The names of a list in a document: the first backquoted span after
/// `marker`, split at commas (line breaks and spaces around the names are
/// the document's layout).
pub(crate) fn documented(doc: &str, marker: &str) -> Vec<String> {
    let at = doc.find(marker).unwrap_or_else(|| panic!("`{marker}` is not in the document"));
    let rest = &doc[at + marker.len()..];
    let open = rest.find('`').expect("a backquoted list after the marker");
    let len = rest[open + 1..].find('`').expect("the end of the list");
    rest[open + 1..open + 1 + len].split(',').map(|s| s.trim().to_owned()).collect()
}

/// The header is the names joined by commas, at compile time.
#[test]
fn the_header_is_the_names_in_order() {
    const BYTES: [u8; header_len(&COLS)] = header_bytes(&COLS);
    assert_eq!(std::str::from_utf8(&BYTES).unwrap(), "n,x,label");
    assert_eq!(header_len::<T>(&[]), 0);
}

/// Values are written as the tables always wrote them: integers in
/// decimal, floats as `Display` (shortest round trip), text quoted only
/// where the CSV needs it.
#[test]
fn values_keep_their_text() {
    let rows = [
        T { n: 7, x: 100.0, s: "a;b".into() },
        T { n: u64::MAX, x: f64::NAN, s: "with, comma".into() },
        T { n: 0, x: -0.0, s: String::new() },
        T { n: 1, x: 1.0 / 3.0, s: "x".into() },
    ];
    let text = String::from_utf8(csv_bytes(&COLS, &rows, true).unwrap()).unwrap();
    assert_eq!(
        text,
        "n,x,label\n7,100,a;b\n18446744073709551615,NaN,\"with, comma\"\n0,-0,\n1,0.3333333333333333,x\n"
    );
    assert_eq!(csv_bytes(&COLS, &rows[..0], true).unwrap(), b"n,x,label\n");
    assert!(csv_bytes(&COLS, &rows[..0], false).unwrap().is_empty());
    assert_eq!(format!("{:?}", COLS[1]), "Column { name: \"x\", kind: \"float\" }");
}

#[test]
fn a_documented_list_is_read_across_lines() {
    let doc = "the table: `a, b,\n  c_d`, and `e`";
    assert_eq!(documented(doc, "the table:"), ["a", "b", "c_d"]);
}
