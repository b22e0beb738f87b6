//! The MuJoCo version an installed `mujoco/mujoco.h` declares, read from the header's text (no
//! C parser: `#define mjVERSION_HEADER 222`). Shared by `build.rs`, which refuses any other
//! version, and the crate's unit tests.

/// The MuJoCo version these bindings are written for (`mjVERSION_HEADER` of 2.2.2).
pub const EXPECTED_VERSION: i64 = 222;

/// The value of the `#define mjVERSION_HEADER N` line of `header` (the text of `mujoco.h`), or
/// why there is none. Only a line that is itself the directive counts (`#`, optional blanks,
/// `define`, blanks, the name, blanks, the value), so a commented-out or differently named
/// define is not taken; anything after the value (a comment) is ignored.
pub fn header_version(header: &str) -> Result<i64, String> {
    for line in header.lines() {
        let Some(rest) = line.trim_start().strip_prefix('#') else {
            continue;
        };
        let Some(rest) = rest.trim_start().strip_prefix("define") else {
            continue;
        };
        if !rest.starts_with([' ', '\t']) {
            continue;
        }
        let mut words = rest.split_whitespace();
        if words.next() != Some("mjVERSION_HEADER") {
            continue;
        }
        let value = words.next().unwrap_or("");
        return value
            .parse()
            .map_err(|_| format!("`#define mjVERSION_HEADER {value}` is not an integer"));
    }
    Err("it has no `#define mjVERSION_HEADER` line: is it really MuJoCo's mujoco.h?".into())
}

/// `Ok` if `header` declares MuJoCo 2.2.2, else what it declares and what to do.
pub fn check_header_version(header: &str) -> Result<(), String> {
    match header_version(header)? {
        EXPECTED_VERSION => Ok(()),
        v => Err(format!(
            "it declares mjVERSION_HEADER = {v}, but this crate supports MuJoCo 2.2.2 \
             ({EXPECTED_VERSION}) only. Install Debian's libmujoco-dev 2.2.2 or point MUJOCO_DIR \
             at a 2.2.2 install"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_debian_2_2_2_header_line_is_read() {
        let text = "#ifndef MUJOCO_MUJOCO_H_\n#define MUJOCO_MUJOCO_H_\n\n\
                    // header version; should match the library version as returned by mj_version()\n\
                    #define mjVERSION_HEADER 222\n";
        assert_eq!(header_version(text), Ok(222));
        assert_eq!(check_header_version(text), Ok(()));
    }

    #[test]
    fn blanks_tabs_and_a_trailing_comment_are_allowed() {
        assert_eq!(
            header_version("  #  define\tmjVERSION_HEADER \t 231 // 2.3.1"),
            Ok(231)
        );
        assert_eq!(header_version("#define mjVERSION_HEADER 222\r\n"), Ok(222));
    }

    #[test]
    fn only_the_directive_itself_counts() {
        let text = "// #define mjVERSION_HEADER 100\n\
                    #define mjVERSION_HEADER_OLD 101\n\
                    #definemjVERSION_HEADER 102\n\
                    #undef mjVERSION_HEADER\n\
                    #define mjVERSION_HEADER 222\n";
        assert_eq!(header_version(text), Ok(222));
    }

    #[test]
    fn another_version_is_refused_naming_both() {
        let e = check_header_version("#define mjVERSION_HEADER 300\n").unwrap_err();
        assert!(e.contains("300") && e.contains("222"), "{e}");
    }

    #[test]
    fn a_missing_or_malformed_define_says_so() {
        let e = header_version("#define mjVERSION_STRING \"2.2.2\"\n").unwrap_err();
        assert!(e.contains("no `#define mjVERSION_HEADER`"), "{e}");
        let e = header_version("#define mjVERSION_HEADER\n").unwrap_err();
        assert!(e.contains("not an integer"), "{e}");
        let e = header_version("#define mjVERSION_HEADER (222)\n").unwrap_err();
        assert!(e.contains("(222)"), "{e}");
    }
}
