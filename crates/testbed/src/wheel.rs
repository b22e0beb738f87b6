//! The Python wheel's names and pytest's verdicts, read for `cargo xtask wheel`.
use std::path::Path;

/// `manylinux_2_36_x86_64` of `generalist-0.1.0-cp39-abi3-manylinux_2_36_x86_64.whl` (the
/// first of a compressed tag set, the PEP 600 one).
pub fn platform_tag(wheel: &Path) -> String {
    let name = wheel
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let plat = name.rsplit('-').next().unwrap_or_default();
    plat.split('.').next().unwrap_or(plat).to_string()
}

/// `2.36` of `manylinux_2_36_x86_64`.
pub fn glibc_of(tag: &str) -> String {
    let mut parts = tag.split('_').skip(1);
    match (parts.next(), parts.next()) {
        (Some(major), Some(minor)) if tag.starts_with("manylinux_") => format!("{major}.{minor}"),
        _ => format!("that of this machine ({tag})"),
    }
}

/// pytest's `FAILED …` lines of `output`, each cut to 300 characters.
pub fn failed_tests(output: &str) -> Vec<String> {
    output
        .lines()
        .filter(|l| l.starts_with("FAILED"))
        .map(|l| l.chars().take(300).collect())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tag_and_its_glibc_come_from_the_file_name() {
        let w = Path::new("/w/generalist-0.1.0-cp39-abi3-manylinux_2_34_x86_64.whl");
        assert_eq!(platform_tag(w), "manylinux_2_34_x86_64");
        assert_eq!(glibc_of(&platform_tag(w)), "2.34");
        let w =
            Path::new("generalist-0.1.0-cp39-abi3-manylinux_2_17_x86_64.manylinux2014_x86_64.whl");
        assert_eq!(platform_tag(w), "manylinux_2_17_x86_64");
        let w = Path::new("generalist-0.1.0-cp39-abi3-linux_x86_64.whl");
        assert!(glibc_of(&platform_tag(w)).contains("linux_x86_64"));
        let out = "x\nFAILED a.py::t - boom\nok\nFAILED b.py::u\n";
        assert_eq!(
            failed_tests(out),
            ["FAILED a.py::t - boom", "FAILED b.py::u"]
        );
    }
}
