//! Comma-separated choices as flags and settings write them
//! (`joints,trig,torque`): one reader for every such list.

/// The words of `text` (split at commas, trimmed, empty ones skipped), each
/// one of `known`, in the order given and without repeats. An unknown word
/// is an error naming `what` it should be and the choices.
pub fn choices<'k>(text: &str, known: &[&'k str], what: &str) -> Result<Vec<&'k str>, String> {
    let mut chosen: Vec<&'k str> = Vec::new();
    for word in text.split(',').map(str::trim).filter(|w| !w.is_empty()) {
        let Some(&name) = known.iter().find(|&&k| k == word) else {
            return Err(format!(
                "unknown {what} `{word}` (choose from {})",
                known.join(", ")
            ));
        };
        if !chosen.contains(&name) {
            chosen.push(name);
        }
    }
    Ok(chosen)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn words_are_trimmed_deduplicated_and_checked() {
        let known = ["a", "b", "all"];
        assert_eq!(choices(" b, a,,b ", &known, "letter"), Ok(vec!["b", "a"]));
        assert_eq!(choices("", &known, "letter"), Ok(vec![]));
        assert_eq!(
            choices("a,c", &known, "letter"),
            Err("unknown letter `c` (choose from a, b, all)".into())
        );
    }
}
