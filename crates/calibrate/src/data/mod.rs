//! The data layer: measurement sets, their files (gpcal's CSV, IPA imports),
//! units, joint and pose tables, and the held-out split. Everything above it
//! (registration, identification, evolved layers) works in SI on these types.

pub mod ipa;
pub mod measurement;
pub mod measurement_csv;
pub mod pose_table;
pub mod split;
pub mod units;
