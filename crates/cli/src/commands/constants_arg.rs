//! `--constants auto|KIND:A,B`: the distribution of ephemeral random constants.

use gpcal_evolve::Constants;

/// The flag's value: a distribution, or `auto`, which picks by whether local
/// search runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ConstantsArg {
    Auto,
    Given(Constants),
}

impl ConstantsArg {
    /// Without local search, constants move only by mutation, and a normal
    /// draw's tails reach coefficients of several units that small steps take
    /// long to find (README: Friedman-I and Nikuradse-I gain, Airfoil loses a
    /// little). With it the constants are fitted, and those tails start some
    /// programs where ten iterations do not recover (README: Poly-10 0.905
    /// with uniform constants, 0.831 with normal).
    pub fn resolve(self, local_search: bool) -> Constants {
        match self {
            ConstantsArg::Given(constants) => constants,
            ConstantsArg::Auto if local_search => Constants::KOZA,
            ConstantsArg::Auto => Constants::OPERON,
        }
    }
}

/// Parse `auto`, `normal:MEAN,SD` or `uniform:LOW,HIGH` (clap's value parser;
/// clap names the flag and the value in front of the message).
pub fn parse_constants(text: &str) -> Result<ConstantsArg, String> {
    if text.trim() == "auto" {
        return Ok(ConstantsArg::Auto);
    }
    parse_distribution(text).map(ConstantsArg::Given)
}

fn parse_distribution(text: &str) -> Result<Constants, String> {
    let (kind, numbers) = text
        .split_once(':')
        .ok_or("expected auto, normal:MEAN,SD or uniform:LOW,HIGH")?;
    let (a, b) = numbers
        .split_once(',')
        .ok_or_else(|| format!("`{numbers}`: expected two numbers, A,B"))?;
    let number = |s: &str| {
        s.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("`{s}` is not a finite number"))
    };
    let (a, b) = (number(a)?, number(b)?);
    match kind.trim() {
        "normal" if b >= 0.0 => Ok(Constants::Normal { mean: a, sd: b }),
        "normal" => Err(format!("the standard deviation {b} is negative")),
        "uniform" if a <= b => Ok(Constants::Uniform { low: a, high: b }),
        "uniform" => Err(format!("the range {a},{b} runs backwards")),
        other => Err(format!(
            "unknown distribution `{other}` (normal or uniform)"
        )),
    }
}

/// The flag's text for `constants`, as it is written in model files.
pub fn describe(constants: Constants) -> String {
    match constants {
        Constants::Normal { mean, sd } => format!("normal:{mean},{sd}"),
        Constants::Uniform { low, high } => format!("uniform:{low},{high}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_kinds_parse_and_print_back() {
        for text in ["normal:0,1", "uniform:-1,1", "normal:2.5,0", "uniform:3,3"] {
            assert_eq!(describe(parse_distribution(text).unwrap()), text);
        }
        assert_eq!(
            parse_constants(" uniform: -2 , 0.5"),
            Ok(ConstantsArg::Given(Constants::Uniform {
                low: -2.0,
                high: 0.5
            }))
        );
    }

    #[test]
    fn auto_is_normal_without_local_search_and_uniform_with_it() {
        let auto = parse_constants("auto").unwrap();
        assert_eq!(
            auto.resolve(false),
            Constants::Normal { mean: 0.0, sd: 1.0 }
        );
        assert_eq!(
            auto.resolve(true),
            Constants::Uniform {
                low: -1.0,
                high: 1.0
            }
        );
        let given = parse_constants("normal:0,2").unwrap();
        assert_eq!(given.resolve(true), given.resolve(false));
    }

    #[test]
    fn bad_values_name_what_is_wrong() {
        let cases = [
            ("normal", "expected auto, normal:MEAN,SD"),
            ("normal:1", "expected two numbers"),
            ("normal:0,x", "`x` is not a finite number"),
            ("normal:0,inf", "`inf` is not a finite number"),
            ("normal:0,-1", "negative"),
            ("uniform:1,-1", "runs backwards"),
            ("gamma:1,1", "unknown distribution `gamma`"),
        ];
        for (text, message) in cases {
            let error = parse_constants(text).unwrap_err();
            assert!(error.contains(message), "{text}: {error}");
        }
    }
}
