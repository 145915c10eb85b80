//! # gpcal-table: numeric CSV tables
//!
//! The files users hand gpcal are spreadsheets' exports: byte-order marks,
//! quoted headers, `\r\n` or lone `\r` line ends, an `id` column of text, an
//! empty cell. [`read_table`] streams such a file into named numeric columns
//! (in parallel pieces, memory the columns plus one chunk), and every problem
//! is said with the file, line and column when a caller uses the column it is
//! in, never before. [`write`](mod@write) produces CSV the reader reads back to the same
//! values, and [`units`] reads the units written into column names.
//!
//! Not here: what the columns mean (measurements, poses, joints live with the
//! calibration), or evaluating programs on them (`gpcal-vm`).
//!
//! ```
//! use std::path::Path;
//! use gpcal_table::{Cells, read_table_from};
//!
//! let text = "id,x_mm,y\nA1,1,2\nA2,3,4\n";
//! let table = read_table_from::<f64, _>(text.as_bytes(), Path::new("t.csv")).unwrap();
//! assert_eq!(table.named("x_mm").unwrap(), [1.0, 3.0]);
//! assert!(table.named("id").unwrap_err().to_string().contains("line 2, column `id`"));
//! let data = table.dataset(&[1, 2], Cells::Finite).unwrap();
//! assert_eq!(data.names(), ["x_mm", "y"]);
//! ```

pub mod checks;
pub mod error;
mod fields;
pub mod files;
pub mod lists;
mod number;
pub mod parts;
mod read;
pub mod units;
pub mod write;

pub use error::{BadCell, CellProblem, TableError};
pub use number::parse_number;
pub use read::{
    Cells, Table, read_dataset, read_dataset_from, read_table, read_table_from,
    read_table_keeping_text, read_table_keeping_text_from,
};
