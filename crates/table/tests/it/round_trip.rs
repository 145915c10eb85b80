//! What gpcal writes as CSV reads back to the same names and values, bit for
//! bit, whatever the names hold (commas, quotes, spaces, other scripts).

use std::path::Path;

use gpcal_table::write::dataset_csv;
use gpcal_table::{Cells, read_table_from};
use gpcal_vm::Dataset;
use proptest::prelude::*;

fn names() -> impl Strategy<Value = Vec<String>> {
    // Any text a header cell can hold: no line ends, not empty.
    proptest::collection::vec("[^\r\n]{1,12}", 1..6).prop_map(|raw| {
        let mut names: Vec<String> = Vec::new();
        for (i, name) in raw.into_iter().enumerate() {
            let name = if name.trim().is_empty() {
                format!("c{i}")
            } else {
                name
            };
            names.push(if names.contains(&name) {
                format!("{name}#{i}")
            } else {
                name
            });
        }
        names
    })
}

fn finite() -> impl Strategy<Value = f64> {
    prop_oneof![
        any::<f64>().prop_filter("finite", |v| v.is_finite()),
        Just(0.0),
        Just(-0.0),
        -1e3..1e3f64,
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn tables_read_back_bit_for_bit(names in names(), rows in 1usize..20, seed in proptest::collection::vec(finite(), 120)) {
        let columns: Vec<Vec<f64>> = (0..names.len())
            .map(|k| (0..rows).map(|r| seed[(k * 17 + r) % seed.len()]).collect())
            .collect();
        let data = Dataset::from_columns(names.clone(), columns).unwrap();
        let text = dataset_csv(&data);
        let back = read_table_from::<f64, _>(text.as_bytes(), Path::new("t.csv")).unwrap();
        prop_assert_eq!(back.names(), &names[..]);
        for k in 0..names.len() {
            let got = back.column(k, Cells::Finite).unwrap();
            prop_assert!(got.iter().zip(data.column(k)).all(|(a, b)| a.to_bits() == b.to_bits()), "{}", text);
        }
        // f32 tables likewise, for values f32 holds.
        let small: Vec<Vec<f32>> = (0..names.len())
            .map(|k| (0..rows).map(|r| (seed[(k + r) % seed.len()] as f32).clamp(-1e30, 1e30)).collect())
            .collect();
        let data32 = Dataset::from_columns(names.clone(), small).unwrap();
        let text = dataset_csv(&data32);
        let back = read_table_from::<f32, _>(text.as_bytes(), Path::new("t.csv")).unwrap();
        for k in 0..names.len() {
            let got = back.column(k, Cells::Finite).unwrap();
            prop_assert!(got.iter().zip(data32.column(k)).all(|(a, b)| a.to_bits() == b.to_bits()), "{}", text);
        }
    }
}
