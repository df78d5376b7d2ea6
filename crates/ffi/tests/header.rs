//! The checked-in C header, `include/anytime_rmpc.h`, is what cbindgen
//! generates from the crate now (with `cbindgen.toml`,
//! [`testkit::c_header`]): the test generates
//! it in memory and fails when the file differs. `UPDATE_HEADER=1` writes
//! the file instead:
//!
//! ```text
//! UPDATE_HEADER=1 cargo test -p anytime-rmpc-ffi --test header
//! ```

use std::path::Path;

#[test]
fn checked_in_header_is_up_to_date() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let generated = testkit::c_header(dir).unwrap_or_else(|e| panic!("{e}"));
    let path = dir.join("include").join("anytime_rmpc.h");
    if std::env::var_os("UPDATE_HEADER").is_some_and(|v| v == "1") {
        std::fs::write(&path, &generated).expect("write the header");
        return;
    }
    let checked_in = std::fs::read_to_string(&path).unwrap_or_default();
    if checked_in != generated {
        let line = checked_in
            .lines()
            .zip(generated.lines())
            .position(|(a, b)| a != b)
            .unwrap_or_else(|| checked_in.lines().count().min(generated.lines().count()));
        panic!(
            "{} is stale (first difference at line {}): the ABI changed. Regenerate it with\n\n    \
             UPDATE_HEADER=1 cargo test -p anytime-rmpc-ffi --test header\n\nand commit it.",
            path.display(),
            line + 1
        );
    }
    // Every function of the ABI is declared.
    for f in ["rmpc_tables_load_file", "rmpc_controller_step", "rmpc_last_error"] {
        assert!(generated.contains(f), "{f} missing from the header");
    }
}
