//! Which rows train a regression and which test it: by row ranges, or a
//! seeded random fraction held out.

use std::ops::Range;
use std::str::FromStr;

use rand::SeedableRng;
use rand::seq::SliceRandom;

use crate::config::ConfigError;

/// A split setting that does not fit the rows.
fn fail(field: &'static str, message: String) -> ConfigError {
    ConfigError { field, message }
}

/// Rows `start..end` (0-based, end exclusive), written `A:B`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RowRange {
    pub start: usize,
    pub end: usize,
}

impl FromStr for RowRange {
    type Err = String;

    fn from_str(text: &str) -> Result<RowRange, String> {
        let (a, b) = text
            .split_once(':')
            .ok_or_else(|| format!("takes A:B, got `{text}`"))?;
        let number = |s: &str| {
            s.trim()
                .parse::<usize>()
                .map_err(|_| format!("`{s}` is not a row number"))
        };
        Ok(RowRange {
            start: number(a)?,
            end: number(b)?,
        })
    }
}

impl std::fmt::Display for RowRange {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}", self.start, self.end)
    }
}

impl RowRange {
    /// The range, if it is non-empty and inside `rows`; `field` names it in the error.
    fn within(self, rows: usize, field: &'static str) -> Result<Range<usize>, ConfigError> {
        if self.start >= self.end || self.end > rows {
            return Err(fail(
                field,
                format!("{self} is not a non-empty range inside the {rows} data rows"),
            ));
        }
        Ok(self.start..self.end)
    }
}

/// How the rows are split (rows count those the fit keeps, after any
/// dropped for invalid cells).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct RowSplit {
    /// Training rows (default: every row not tested).
    pub train_rows: Option<RowRange>,
    /// Test rows; they must not overlap the training rows.
    pub test_rows: Option<RowRange>,
    /// Hold out this fraction of the training rows at random instead.
    pub holdout: Option<f64>,
    /// The draw of `holdout`.
    pub seed: u64,
}

/// The rows each part of the fit uses, in order.
#[derive(Clone, Debug, PartialEq)]
pub struct Split {
    pub train: Vec<usize>,
    pub test: Vec<usize>,
}

impl RowSplit {
    /// The split of `rows` rows.
    pub fn split(&self, rows: usize) -> Result<Split, ConfigError> {
        if self.test_rows.is_some() && self.holdout.is_some() {
            return Err(fail("holdout", "and test rows cannot both be given".into()));
        }
        if let (None, Some(f)) = (self.test_rows, self.holdout) {
            let train = self
                .train_rows
                .map(|r| r.within(rows, "train_rows"))
                .transpose()?;
            let split = self.held_out(train.unwrap_or(0..rows), f)?;
            if split.train.is_empty() {
                return Err(fail("train_rows", "no training rows".into()));
            }
            return Ok(split);
        }
        let (train, test) = self.ranges(rows)?;
        Ok(Split {
            train: train.into_iter().flatten().collect(),
            test: test.collect(),
        })
    }

    /// The split of `rows` rows as ranges: the training rows (one range, or
    /// the rows before and after the test rows) and the test rows. A random
    /// holdout has no ranges: refused, naming the setting.
    pub fn ranges(&self, rows: usize) -> Result<(Vec<Range<usize>>, Range<usize>), ConfigError> {
        if self.test_rows.is_some() && self.holdout.is_some() {
            return Err(fail("holdout", "and test rows cannot both be given".into()));
        }
        if self.holdout.is_some() {
            return Err(fail(
                "holdout",
                "draws rows from all over the file: give test rows (a range) instead".into(),
            ));
        }
        let train = self
            .train_rows
            .map(|r| r.within(rows, "train_rows"))
            .transpose()?;
        let (train, test) = match self.test_rows {
            Some(t) => {
                let test = t.within(rows, "test_rows")?;
                if let Some(train) = &train
                    && train.start < test.end
                    && test.start < train.end
                {
                    return Err(fail(
                        "train_rows",
                        format!(
                            "{} and test rows {t} overlap: a test on training rows says nothing",
                            self.train_rows.unwrap_or(RowRange { start: 0, end: 0 })
                        ),
                    ));
                }
                let train = match train {
                    Some(r) => vec![r],
                    None => [0..test.start, test.end..rows]
                        .into_iter()
                        .filter(|r| !r.is_empty())
                        .collect(),
                };
                (train, test)
            }
            None => (vec![train.unwrap_or(0..rows)], 0..0),
        };
        if train.iter().all(|r| r.is_empty()) {
            return Err(fail("train_rows", "no training rows".into()));
        }
        Ok((train, test))
    }

    /// A random `fraction` of `rows` held out, drawn from the seed.
    fn held_out(&self, rows: Range<usize>, fraction: f64) -> Result<Split, ConfigError> {
        if !(0.0..1.0).contains(&fraction) {
            return Err(fail(
                "holdout",
                format!("must be in [0, 1), got {fraction}"),
            ));
        }
        let mut order: Vec<usize> = rows.collect();
        order.shuffle(&mut rand_pcg::Pcg64Mcg::seed_from_u64(self.seed ^ 0x7e57));
        let n_test = (order.len() as f64 * fraction).round() as usize;
        if fraction > 0.0 && n_test == 0 {
            return Err(fail(
                "holdout",
                format!(
                    "{fraction} of {} rows holds out no row; give a larger fraction",
                    order.len()
                ),
            ));
        }
        let test = order.split_off(order.len() - n_test);
        Ok(Split { train: order, test })
    }
}

impl Split {
    /// Whether training uses every row in file order (the data then moves, uncopied).
    pub fn is_identity(&self, rows: usize) -> bool {
        self.test.is_empty()
            && self.train.len() == rows
            && self.train.iter().enumerate().all(|(i, &r)| i == r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn range(text: &str) -> RowRange {
        text.parse().unwrap()
    }

    #[test]
    fn ranges_parse_and_print_back() {
        assert_eq!(range(" 3 : 10"), RowRange { start: 3, end: 10 });
        assert_eq!(range("3:10").to_string(), "3:10");
        assert!("3".parse::<RowRange>().unwrap_err().contains("A:B"));
        assert!("a:3".parse::<RowRange>().unwrap_err().contains("`a`"));
    }

    #[test]
    fn a_fraction_holds_out_that_share_and_every_row_is_used_once() {
        let split = RowSplit {
            holdout: Some(0.25),
            seed: 7,
            ..RowSplit::default()
        }
        .split(100)
        .unwrap();
        assert_eq!(split.test.len(), 25);
        let mut all: Vec<usize> = split.train.iter().chain(&split.test).copied().collect();
        all.sort();
        assert_eq!(all, (0..100).collect::<Vec<_>>());
    }

    #[test]
    fn test_rows_default_the_training_rows_to_the_rest() {
        let split = RowSplit {
            test_rows: Some(range("10:20")),
            ..RowSplit::default()
        }
        .split(30)
        .unwrap();
        assert_eq!(split.test, (10..20).collect::<Vec<_>>());
        assert_eq!(split.train.len(), 20);
        assert!(!split.train.contains(&15));
    }

    #[test]
    fn bad_splits_name_the_setting() {
        let err = |s: RowSplit, rows| s.split(rows).unwrap_err();
        let overlap = RowSplit {
            train_rows: Some(range("0:20")),
            test_rows: Some(range("10:30")),
            ..RowSplit::default()
        };
        assert!(err(overlap, 40).message.contains("overlap"));
        let outside = RowSplit {
            test_rows: Some(range("10:50")),
            ..RowSplit::default()
        };
        assert_eq!(err(outside, 40).field, "test_rows");
        let none = RowSplit {
            holdout: Some(0.001),
            ..RowSplit::default()
        };
        assert!(err(none, 40).message.contains("holds out no row"));
    }
}
