//! Helpers shared by the task tests.
#![allow(dead_code)]
use box2d::Backend;

/// Whether this build has the pybox2d backend. Without it a test is skipped, except under
/// `cargo xtask test` (which sets `GENERALIST_REQUIRE_PYBOX2D`, having fetched the archive),
/// where a missing backend is a bug.
pub fn pybox2d_built() -> bool {
    let built = Backend::Pybox2d23.is_available();
    if !built {
        assert!(
            std::env::var_os("GENERALIST_REQUIRE_PYBOX2D").is_none(),
            "this build must have the pybox2d backend (cargo xtask deps fetches its archive)"
        );
        eprintln!("skipped: this build has no pybox2d backend (run `cargo xtask deps`)");
    }
    built
}
