//! Units written into column names: `x_mm`, `q2_deg`, `std_z_m`.
//!
//! gpcal's files name each quantity's unit in its header, so a file in
//! millimetres and degrees reads as it is, whatever the command-line flags say.

/// What a unit measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    Angle,
    Length,
}

impl Quantity {
    /// The quantity in a sentence: "an angle", "a length".
    pub fn noun(self) -> &'static str {
        match self {
            Quantity::Angle => "an angle",
            Quantity::Length => "a length",
        }
    }

    /// The suffixes of its units, SI first: `rad, deg` or `m, mm`.
    pub fn suffixes(self) -> [&'static str; 2] {
        match self {
            Quantity::Angle => ["rad", "deg"],
            Quantity::Length => ["m", "mm"],
        }
    }
}

/// Why `column`, in `unit`, cannot hold `what`, which is `expected`.
pub fn wrong_unit(column: &str, unit: Unit, expected: Quantity, what: &str) -> String {
    format!(
        "column `{column}` is in {} unit, but {what} is {}",
        unit.quantity.noun(),
        expected.noun()
    )
}

/// A unit gpcal reads: its suffix, what it measures and its factor to SI (rad, m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unit {
    pub suffix: &'static str,
    pub quantity: Quantity,
    pub to_si: f64,
}

/// Every unit suffix a column name may end in.
pub const UNITS: [Unit; 4] = [
    Unit {
        suffix: "rad",
        quantity: Quantity::Angle,
        to_si: 1.0,
    },
    Unit {
        suffix: "deg",
        quantity: Quantity::Angle,
        to_si: std::f64::consts::PI / 180.0,
    },
    Unit {
        suffix: "m",
        quantity: Quantity::Length,
        to_si: 1.0,
    },
    Unit {
        suffix: "mm",
        quantity: Quantity::Length,
        to_si: 1e-3,
    },
];

/// `name_unit` split into the name and its unit, when the suffix is one.
pub fn split_unit(column: &str) -> Option<(&str, Unit)> {
    let (name, suffix) = column.rsplit_once('_')?;
    let unit = UNITS.iter().find(|u| u.suffix == suffix)?;
    Some((name, *unit))
}

/// The unit of the column for quantity `base` in `names`: `Ok(None)` when no
/// column is called `base` or `base_<unit>`, an error when several are.
/// A bare `base` column has no unit (`None` in the pair).
pub fn find_quantity(
    names: &[String],
    base: &str,
) -> Result<Option<(usize, Option<Unit>)>, String> {
    let mut found: Option<(usize, Option<Unit>)> = None;
    for (index, column) in names.iter().enumerate() {
        let unit = if column == base {
            None
        } else {
            match split_unit(column) {
                Some((name, unit)) if name == base => Some(unit),
                _ => continue,
            }
        };
        if let Some((first, _)) = found {
            return Err(format!(
                "`{base}` appears twice (columns `{}` and `{column}`)",
                names[first]
            ));
        }
        found = Some((index, unit));
    }
    Ok(found)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suffixes_name_their_unit() {
        assert_eq!(
            split_unit("x_mm").map(|(n, u)| (n, u.to_si)),
            Some(("x", 1e-3))
        );
        assert_eq!(split_unit("std_x_m").map(|(n, _)| n), Some("std_x"));
        assert_eq!(split_unit("q1_deg").unwrap().1.quantity, Quantity::Angle);
        assert!(split_unit("temperature_c").is_none());
        assert!(split_unit("x").is_none());
    }

    #[test]
    fn quantities_are_found_once_with_or_without_a_unit() {
        let names: Vec<String> = ["q1", "x_mm", "y_m", "x2"].map(String::from).to_vec();
        assert_eq!(find_quantity(&names, "q1").unwrap(), Some((0, None)));
        assert_eq!(find_quantity(&names, "x").unwrap().unwrap().0, 1);
        assert_eq!(find_quantity(&names, "z").unwrap(), None);
        let twice: Vec<String> = ["x_m", "x_mm"].map(String::from).to_vec();
        assert!(
            find_quantity(&twice, "x")
                .unwrap_err()
                .contains("appears twice")
        );
    }
}
