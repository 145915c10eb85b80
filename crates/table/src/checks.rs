//! The properties the table fuzz target checks, as plain functions: `fuzz/`
//! calls them on arbitrary bytes and `tests/fuzz_corpus.rs` replays the
//! committed corpus through them, so CI covers them. Each panics when its
//! property fails.

use std::path::Path;

use gpcal_vm::Real;

use crate::read::{Cells, Table, read_table_from};
use crate::write::dataset_csv;

/// Read arbitrary bytes as a CSV table in both precisions: never panics;
/// what reads is consistent (line numbers past the header, in order), and
/// the usable columns written back read back to the same values, bit for bit.
pub fn read_csv_bytes(bytes: &[u8]) {
    check_precision::<f64>(bytes);
    check_precision::<f32>(bytes);
}

fn check_precision<T: Real>(bytes: &[u8]) {
    let Ok(table) = read_table_from::<T, _>(bytes, Path::new("fuzz.csv")) else {
        return;
    };
    let mut last_line = 1;
    for row in 0..table.rows() {
        let line = table.line_of(row);
        assert!(
            line > last_line,
            "line {line} of row {row} after {last_line}"
        );
        last_line = line;
    }
    round_trip(&table);
}

fn round_trip<T: Real>(table: &Table<T>) {
    let usable: Vec<usize> = (0..table.names().len())
        .filter(|&k| table.check(k, Cells::Finite).is_ok())
        .collect();
    if usable.is_empty() {
        return;
    }
    let data = table
        .dataset(&usable, Cells::Finite)
        .expect("checked columns are usable");
    let text = dataset_csv(&data);
    let back = read_table_from::<T, _>(text.as_bytes(), Path::new("back.csv"))
        .unwrap_or_else(|e| panic!("written table does not read back: {e}\n{text}"));
    assert_eq!(back.names(), data.names(), "{text}");
    for k in 0..data.num_vars() {
        let again = back
            .column(k, Cells::Finite)
            .expect("written cells are finite");
        let same = again
            .iter()
            .zip(data.column(k))
            .all(|(a, b)| a.to_f64().to_bits() == b.to_f64().to_bits());
        assert!(
            same && again.len() == data.rows(),
            "column {k} changed:\n{text}"
        );
    }
}
