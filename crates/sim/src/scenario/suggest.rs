//! "Did you mean …?": the nearest valid key (or variant) for an unknown
//! one, from the parser's "unknown field `horizn`, expected one of
//! `name`, …, `horizon`, …" message.
//!
//! The nearest name is the one at the smallest Damerau–Levenshtein distance
//! (letters case-folded; `strsim`), offered only when that distance is at
//! most a third of the longer name (and at least 1 edit is allowed), so
//! that an unrelated key gets no suggestion.

/// The text that follows the parser's error: `did you mean `horizon`?`
/// on a line of its own (or nothing).
pub(crate) fn hint(error: &toml::de::Error) -> String {
    match did_you_mean(error.message()) {
        Some(k) => {
            let sep = if error.to_string().ends_with('\n') { "" } else { "\n" };
            format!("{sep}did you mean `{k}`?")
        }
        None => String::new(),
    }
}

/// The suggestion for a parser message, if it names an unknown field or
/// variant and one of the expected names is near it.
pub(crate) fn did_you_mean(message: &str) -> Option<String> {
    let (_, rest) = message
        .split_once("unknown field `")
        .or_else(|| message.split_once("unknown variant `"))?;
    let (typo, rest) = rest.split_once('`')?;
    let (_, expected) = rest.split_once("expected")?;
    let candidates = expected.split('`').skip(1).step_by(2);
    let typo_lower = typo.to_lowercase();
    let (best, distance) = candidates
        .map(|c| (c, strsim::damerau_levenshtein(&typo_lower, &c.to_lowercase())))
        .min_by_key(|&(_, d)| d)?;
    let allowed = (typo.chars().count().max(best.chars().count()) / 3).max(1);
    (distance <= allowed && best != typo).then(|| best.to_owned())
}

#[cfg(test)]
mod tests;
