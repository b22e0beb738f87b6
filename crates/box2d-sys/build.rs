//! Build the C++ shim (`csrc/shim.cpp`) against the system Box2D 2.4 and link `libbox2d`.
//!
//! Lookup order: `BOX2D_DIR` (a prefix holding `include/box2d/box2d.h` and `lib/libbox2d.*`),
//! then pkg-config `box2d >= 2.4`. Under `DOCS_RS` nothing is compiled or linked.

use std::env;
use std::path::PathBuf;

const INSTALL_HINT: &str = "install the system library with \
    `sudo apt-get install libbox2d-dev pkg-config` (Debian/Ubuntu ship Box2D 2.4.1), \
    or set BOX2D_DIR to a prefix containing include/box2d/box2d.h and lib/libbox2d.so";

fn main() {
    println!("cargo:rerun-if-changed=csrc/shim.cpp");
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=BOX2D_DIR");
    println!("cargo:rerun-if-env-changed=DOCS_RS");
    if env::var_os("DOCS_RS").is_some() {
        return;
    }

    let mut version = String::from("unknown (BOX2D_DIR)");
    let include_paths: Vec<PathBuf> = if let Some(dir) = env::var_os("BOX2D_DIR") {
        let dir = PathBuf::from(dir);
        let header = dir.join("include/box2d/box2d.h");
        if !header.exists() {
            panic!(
                "BOX2D_DIR={} has no include/box2d/box2d.h; {INSTALL_HINT}",
                dir.display()
            );
        }
        for lib in ["lib", "lib64", "lib/x86_64-linux-gnu"] {
            let p = dir.join(lib);
            if p.exists() {
                println!("cargo:rustc-link-search=native={}", p.display());
            }
        }
        println!("cargo:rustc-link-lib=box2d");
        vec![dir.join("include")]
    } else {
        match pkg_config::Config::new()
            .atleast_version("2.4")
            .probe("box2d")
        {
            Ok(lib) => {
                version = lib.version.clone();
                lib.include_paths
            }
            Err(e) => panic!("Box2D >= 2.4 not found through pkg-config ({e}); {INSTALL_HINT}"),
        }
    };

    let mut build = cc::Build::new();
    build
        .cpp(true)
        .std("c++17")
        .file("csrc/shim.cpp")
        .warnings(true);
    for inc in &include_paths {
        build.include(inc);
        // pkg-config reports `<prefix>/include/box2d`; the shim includes `<box2d/box2d.h>`.
        if let Some(parent) = inc.parent() {
            build.include(parent);
        }
        println!("cargo:include={}", inc.display());
    }
    build.compile("b2shim");
    // The library's own `b2_version` says 2.4.0 in 2.4.1; pkg-config knows the package version.
    println!("cargo:rustc-env=BOX2D_SYS_LIB_VERSION={version}");
}
