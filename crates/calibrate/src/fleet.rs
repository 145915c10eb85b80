//! Fleet files: several robot cells to calibrate in one job, each with the
//! options its own `gpcal calibrate` would take.
//!
//! ```toml
//! [defaults]                  # every cell's options, unless its own say otherwise
//! method = "parametric,hybrid"
//! seed = 3
//!
//! [[cell]]
//! name = "line-1"             # names the cell in messages (default: its data file)
//! robot = "ur10"              # a built-in name, or a description file
//! data = "line-1.csv"
//! output = "line-1-model.json"
//! report = "line-1-report.json"
//! ```
//!
//! Keys are `calibrate`'s long option names (`split-seed` or `split_seed`);
//! `true` gives a flag, `false` leaves it out, an array is a comma-separated
//! list. Paths are relative to the fleet file's folder, so a fleet moves
//! with its data. Reading the file checks its shape; what each option says
//! is checked by the caller, as `calibrate` checks its flags.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::error::CalibrateError;

/// Options whose values are paths (resolved against the fleet file's folder).
const PATH_OPTIONS: &[&str] = &[
    "data",
    "validate",
    "truth",
    "output",
    "robot-out",
    "report",
    "plots",
];

/// Most cells in one fleet file: far beyond any fleet, it bounds the work a
/// mistyped generator can ask for before anything runs.
pub const MAX_CELLS: usize = 100_000;

/// One option of a cell: a value, or a flag that takes none.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum OptionValue {
    Value(String),
    Flag,
}

/// One robot cell of a fleet.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FleetCell {
    /// What messages call it: its `name`, else its data file.
    pub name: String,
    /// Its options (the defaults, then its own), by option name.
    pub options: BTreeMap<String, OptionValue>,
}

impl FleetCell {
    /// The options as command-line words: `--name value` or `--flag`.
    pub fn arguments(&self) -> Vec<String> {
        let mut words = Vec::new();
        for (name, value) in &self.options {
            words.push(format!("--{name}"));
            if let OptionValue::Value(v) = value {
                words.push(v.clone());
            }
        }
        words
    }
}

/// The cells of the fleet file `label` (its text `text`), paths resolved
/// against `folder`.
pub fn read_fleet(
    text: &str,
    label: &str,
    folder: &Path,
) -> Result<Vec<FleetCell>, CalibrateError> {
    let bad = |message: String| CalibrateError::BadFile {
        path: PathBuf::from(label),
        message,
    };
    let table: toml::Table = text
        .parse()
        .map_err(|e| bad(gpcal_kinematics::description::toml_message(text, &e)))?;
    for key in table.keys() {
        if key != "defaults" && key != "cell" {
            return Err(bad(format!(
                "unknown key `{key}` (a fleet file holds [defaults] and [[cell]] tables)"
            )));
        }
    }
    let defaults = match table.get("defaults") {
        None => BTreeMap::new(),
        Some(toml::Value::Table(t)) => options_of(t, folder, "[defaults]")
            .map_err(bad)?
            .into_iter()
            .filter_map(|(name, value)| Some((name, value?)))
            .collect(),
        Some(_) => return Err(bad("`defaults` must be a table ([defaults])".into())),
    };
    if defaults.contains_key("name") {
        return Err(bad("[defaults]: `name` belongs to each cell".into()));
    }
    let cells = match table.get("cell") {
        Some(toml::Value::Array(cells)) if !cells.is_empty() => cells,
        Some(toml::Value::Array(_)) | None => {
            return Err(bad("no cells: add a [[cell]] table per robot".into()));
        }
        Some(_) => return Err(bad("`cell` must be tables ([[cell]])".into())),
    };
    if cells.len() > MAX_CELLS {
        return Err(bad(format!(
            "{} cells; at most {MAX_CELLS} in one file",
            cells.len()
        )));
    }
    let mut out = Vec::with_capacity(cells.len());
    for (i, cell) in cells.iter().enumerate() {
        let at = format!("cell {}", i + 1);
        let toml::Value::Table(own) = cell else {
            return Err(bad(format!("{at}: must be a table ([[cell]])")));
        };
        let mut options = defaults.clone();
        let mut own = options_of(own, folder, &at).map_err(bad)?;
        let name = match own.remove("name") {
            Some(Some(OptionValue::Value(name))) if !name.trim().is_empty() => Some(name),
            Some(_) => return Err(bad(format!("{at}: `name` must be a non-empty string"))),
            None => None,
        };
        // `false` in a cell drops a flag its defaults set.
        for (option, value) in own {
            match value {
                Some(value) => options.insert(option, value),
                None => options.remove(&option),
            };
        }
        let name = name.unwrap_or_else(|| match options.get("data") {
            Some(OptionValue::Value(data)) => data.clone(),
            _ => at.clone(),
        });
        for required in ["robot", "data"] {
            if !options.contains_key(required) {
                return Err(bad(format!("{at} (`{name}`): no `{required}`")));
            }
        }
        out.push(FleetCell { name, options });
    }
    Ok(out)
}

/// A table's options, names in `calibrate`'s spelling, paths resolved;
/// `None` where a flag is set to `false`.
fn options_of(
    table: &toml::Table,
    folder: &Path,
    at: &str,
) -> Result<BTreeMap<String, Option<OptionValue>>, String> {
    let mut options = BTreeMap::new();
    for (key, value) in table {
        let name = key.replace('_', "-");
        if name == "fleet" {
            return Err(format!("{at}: `fleet` cannot be an option of a cell"));
        }
        if !name
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-')
            || name.is_empty()
            || name.starts_with('-')
        {
            return Err(format!("{at}: `{key}` is not an option name"));
        }
        let text = match value {
            toml::Value::String(s) => Some(s.clone()),
            toml::Value::Integer(n) => Some(n.to_string()),
            toml::Value::Float(x) => Some(x.to_string()),
            toml::Value::Boolean(true) => None,
            toml::Value::Boolean(false) => {
                options.insert(name, None);
                continue;
            }
            toml::Value::Array(items) => {
                let mut parts = Vec::with_capacity(items.len());
                for item in items {
                    parts.push(match item {
                        toml::Value::String(s) => s.clone(),
                        toml::Value::Integer(n) => n.to_string(),
                        toml::Value::Float(x) => x.to_string(),
                        _ => {
                            return Err(format!(
                                "{at}: `{key}`: list items must be strings or numbers"
                            ));
                        }
                    });
                }
                Some(parts.join(","))
            }
            _ => {
                return Err(format!(
                    "{at}: `{key}` must be a string, number, true/false or a list"
                ));
            }
        };
        let value = match text {
            None => OptionValue::Flag,
            Some(text) if is_path(&name, &text) => {
                OptionValue::Value(folder.join(&text).display().to_string())
            }
            Some(text) => OptionValue::Value(text),
        };
        options.insert(name, Some(value));
    }
    Ok(options)
}

/// Whether option `name` with `value` names a file: the path options, and a
/// robot given as a description file rather than a built-in name.
fn is_path(name: &str, value: &str) -> bool {
    PATH_OPTIONS.contains(&name)
        || (name == "robot"
            && (value.contains('/')
                || value.contains(std::path::MAIN_SEPARATOR)
                || value.ends_with(".toml")
                || value.ends_with(".urdf")))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str) -> Result<Vec<FleetCell>, String> {
        read_fleet(text, "fleet.toml", Path::new("/cells")).map_err(|e| e.to_string())
    }

    #[test]
    fn cells_take_the_defaults_then_their_own_options() {
        let cells = read(
            r#"
            [defaults]
            method = "parametric,hybrid"
            seed = 3
            no_orientation = true
            [[cell]]
            name = "line-1"
            robot = "ur10"
            data = "a.csv"
            seed = 4
            [[cell]]
            robot = "arms/kr5.toml"
            data = "b/b.csv"
            functions = ["add", "mul"]
            holdout = 0.25
            no-orientation = false
            "#,
        )
        .unwrap();
        assert_eq!(cells.len(), 2);
        assert_eq!(cells[0].name, "line-1");
        assert_eq!(
            cells[0].arguments(),
            [
                "--data",
                "/cells/a.csv",
                "--method",
                "parametric,hybrid",
                "--no-orientation",
                "--robot",
                "ur10",
                "--seed",
                "4"
            ]
        );
        // No name: the data file names it; a robot file is a path; false drops a flag.
        assert_eq!(cells[1].name, "/cells/b/b.csv");
        assert_eq!(
            cells[1].arguments(),
            [
                "--data",
                "/cells/b/b.csv",
                "--functions",
                "add,mul",
                "--holdout",
                "0.25",
                "--method",
                "parametric,hybrid",
                "--robot",
                "/cells/arms/kr5.toml",
                "--seed",
                "3"
            ]
        );
    }

    #[test]
    fn malformed_fleets_are_refused_with_where_and_why() {
        for (text, expected) in [
            ("[[cell]\nrobot = 1", "fleet.toml: "),
            ("", "no cells"),
            ("robot = \"ur10\"", "unknown key `robot`"),
            (
                "[defaults]\nname = \"x\"\n[[cell]]\nrobot = \"a\"\ndata = \"b\"",
                "`name` belongs to each cell",
            ),
            ("[[cell]]\nrobot = \"ur10\"", "cell 1 (`cell 1`): no `data`"),
            (
                "[[cell]]\ndata = \"a.csv\"",
                "cell 1 (`/cells/a.csv`): no `robot`",
            ),
            (
                "[[cell]]\nrobot = \"a\"\ndata = \"b\"\nfleet = \"f.toml\"",
                "cell 1: `fleet` cannot",
            ),
            (
                "[[cell]]\nrobot = \"a\"\ndata = \"b\"\nseed = { a = 1 }",
                "cell 1: `seed` must be",
            ),
            (
                "[[cell]]\nrobot = \"a\"\ndata = \"b\"\nfunctions = [true]",
                "list items",
            ),
            (
                "[[cell]]\nrobot = \"a\"\ndata = \"b\"\n\"--x\" = 1",
                "is not an option name",
            ),
            (
                "[[cell]]\nrobot = \"a\"\ndata = \"b\"\nname = \"\"",
                "`name` must be a non-empty",
            ),
            ("cell = 3", "`cell` must be tables"),
        ] {
            let error = read(text).unwrap_err();
            assert!(error.contains(expected), "{text:?}: {error}");
            assert!(error.starts_with("fleet.toml: "), "{error}");
            assert!(!error.contains('\n'), "{error}");
        }
    }
}
