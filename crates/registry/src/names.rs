//! Reading a choice by its name: every enum a front end selects by name (`--split strict`,
//! `split="strict"` in Python, a study plan's budget) parses through `FromStr` with one table of
//! names per type, and one error that names what was given and what is accepted.

/// A name that is none of a vocabulary's, e.g. `--split sideways`.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown {what} `{given}`: expected {expected}")]
pub struct UnknownName {
    /// What was being chosen, e.g. `split rule`.
    pub what: &'static str,
    /// The name given.
    pub given: String,
    /// The accepted names, e.g. `strict or nonstrict`.
    pub expected: String,
}

/// `given` read as one of `names` (each a name and the value it stands for; several names may
/// stand for one value, the first of them is the one the error lists), ignoring ASCII case.
///
/// # Errors
/// [`UnknownName`] listing the accepted names.
pub fn parse_name<T: Copy + PartialEq>(
    what: &'static str,
    given: &str,
    names: &[(&str, T)],
) -> Result<T, UnknownName> {
    if let Some(&(_, v)) = names
        .iter()
        .find(|(n, _)| n.eq_ignore_ascii_case(given.trim()))
    {
        return Ok(v);
    }
    let mut listed: Vec<&str> = Vec::new();
    for (k, (n, v)) in names.iter().enumerate() {
        if !names[..k].iter().any(|(_, w)| w == v) {
            listed.push(n);
        }
    }
    let expected = match listed.split_last() {
        Some((last, [])) => (*last).to_string(),
        Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
        None => "nothing".to_string(),
    };
    Err(UnknownName {
        what,
        given: given.to_string(),
        expected,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_name_reads_in_any_case_and_an_unknown_one_lists_each_value_once() {
        let names = [("up", 1), ("north", 1), ("down", 2), ("level", 3)];
        assert_eq!(parse_name("way", "NORTH", &names), Ok(1));
        assert_eq!(parse_name("way", "down", &names), Ok(2));
        let e = parse_name("way", "sideways", &names).unwrap_err();
        assert_eq!(
            e.to_string(),
            "unknown way `sideways`: expected up, down or level"
        );
    }
}
