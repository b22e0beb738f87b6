//! The one rule for tests that need the pybox2d backend, shared by this crate's tests and its
//! dependents' (`tasks`): run when built, otherwise skip visibly, or fail where skipping would
//! hide a broken build.

use std::io::Write;

use crate::{Backend, BackendExt};

/// How to get the backend, in every skip and failure message.
const INSTALL: &str = "install with `cargo xtask deps`, which fetches its source archive, then \
                       rebuild";

/// Whether a test that needs the pybox2d (Box2D 2.3) backend can run in this build.
///
/// `true` when the backend is built. Without it, the test should return early: this prints
/// `SKIPPED: <test>: …` to stderr and returns `false`, unless a skip is not allowed: under CI
/// (`CI` set to `true` or `1`) or with `GENERALIST_REQUIRE_PYBOX2D` set (to anything but an
/// empty string or `0`; `cargo xtask test` sets it, having fetched the archive). There it
/// panics, failing the test.
///
/// For tests only, not part of the API.
///
/// # Panics
/// When the backend is missing and a skip is not allowed.
#[doc(hidden)]
pub fn pybox2d_or_skip(test: &str) -> bool {
    let var = |name| std::env::var(name).ok();
    match pybox2d_rule(
        Backend::Pybox2d23.is_available(),
        var("CI").as_deref(),
        var("GENERALIST_REQUIRE_PYBOX2D").as_deref(),
    ) {
        Rule::Run => true,
        Rule::Skip => {
            // Straight to the process's stderr: the test harness captures `eprintln!` and
            // shows it only for failing tests, which would hide the skip.
            let _ = writeln!(
                std::io::stderr(),
                "SKIPPED: {test}: this build has no pybox2d (Box2D 2.3) backend ({INSTALL})"
            );
            false
        }
        Rule::Fail(why) => panic!(
            "{test}: this build has no pybox2d (Box2D 2.3) backend, and {why} does not allow \
             skipping the test ({INSTALL})"
        ),
    }
}

/// What a test that needs pybox2d does.
#[derive(Debug, PartialEq, Eq)]
pub(crate) enum Rule {
    Run,
    Skip,
    /// Fail, naming the variable that forbids the skip.
    Fail(&'static str),
}

/// The decision of [`pybox2d_or_skip`], from whether the backend is built and the values of
/// `CI` and `GENERALIST_REQUIRE_PYBOX2D`.
pub(crate) fn pybox2d_rule(built: bool, ci: Option<&str>, require: Option<&str>) -> Rule {
    if built {
        Rule::Run
    } else if ci.is_some_and(|v| v == "1" || v.eq_ignore_ascii_case("true")) {
        Rule::Fail("CI")
    } else if require.is_some_and(|v| !v.is_empty() && v != "0") {
        Rule::Fail("GENERALIST_REQUIRE_PYBOX2D")
    } else {
        Rule::Skip
    }
}
