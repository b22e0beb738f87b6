//! Finds the installed `mujoco/mujoco.h`, checks it is MuJoCo 2.2.2 and links `libmujoco`. The
//! crate compiles the committed bindings (`src/bindings.rs`); with the `bindgen` feature this
//! script also tells their generator (`src/bin/mujoco-sys-bindings.rs`) which header it
//! accepted. Nothing here needs libclang.
//!
//! Knobs (each re-runs the script when changed):
//! - `MUJOCO_DIR`: an install prefix holding `include/mujoco/mujoco.h` and `lib/libmujoco.so`;
//! - `MUJOCO_INCLUDE_DIR` / `MUJOCO_LIB_DIR`: the two directories separately (they win over
//!   `MUJOCO_DIR`).
//!
//! Without them the system paths are used (Debian: `apt-get install libmujoco-dev`).

mod header_version;

use std::env;
use std::path::{Path, PathBuf};

/// Read an env var and ask cargo to re-run when it changes.
fn env_path(name: &str) -> Option<PathBuf> {
    println!("cargo:rerun-if-env-changed={name}");
    env::var_os(name)
        .filter(|v| !v.is_empty())
        .map(PathBuf::from)
}

/// The system include directories a C compiler would search for `<mujoco/mujoco.h>`.
fn system_include_dirs() -> Vec<PathBuf> {
    let mut dirs = vec![PathBuf::from("/usr/local/include")];
    if let Ok(target) = env::var("TARGET") {
        // Debian multiarch triple, e.g. x86_64-linux-gnu.
        let mut parts = target.split('-');
        if let (Some(arch), Some(_vendor), Some(os), Some(abi)) =
            (parts.next(), parts.next(), parts.next(), parts.next())
        {
            dirs.push(PathBuf::from(format!("/usr/include/{arch}-{os}-{abi}")));
        }
    }
    dirs.push(PathBuf::from("/usr/include"));
    dirs
}

fn main() {
    println!("cargo:rerun-if-changed=wrapper.h");
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=header_version.rs");
    println!("cargo:rerun-if-env-changed=DOCS_RS");
    if env::var_os("DOCS_RS").is_some() {
        // docs.rs has no MuJoCo: document the committed bindings, link nothing.
        return;
    }

    let prefix = env_path("MUJOCO_DIR");
    let include_dir =
        env_path("MUJOCO_INCLUDE_DIR").or_else(|| prefix.as_ref().map(|p| p.join("include")));
    let lib_dir = env_path("MUJOCO_LIB_DIR").or_else(|| prefix.as_ref().map(|p| p.join("lib")));

    // Find the header ourselves, to fail with a useful message.
    let search: Vec<PathBuf> = match &include_dir {
        Some(d) => vec![d.clone()],
        None => system_include_dirs(),
    };
    let header = search
        .iter()
        .map(|d| d.join("mujoco").join("mujoco.h"))
        .find(|h| h.is_file());
    let Some(header) = header else {
        panic!(
            "mujoco-sys: cannot find <mujoco/mujoco.h> (looked in {search:?}).\n\
             Install MuJoCo 2.2.2: `apt-get install libmujoco-dev`,\n\
             or point MUJOCO_DIR at a prefix with include/ and lib/ \
             (or set MUJOCO_INCLUDE_DIR and MUJOCO_LIB_DIR)."
        );
    };
    println!("cargo:rerun-if-changed={}", header.display());
    let include_root = header
        .parent()
        .and_then(Path::parent)
        .expect("header path has two parents")
        .to_path_buf();

    // Refuse any header other than MuJoCo 2.2.2: the bindings and the safe layer rely on its
    // API, layouts and semantics.
    let text = std::fs::read_to_string(&header).unwrap_or_else(|e| {
        panic!(
            "mujoco-sys: cannot read {}: {e} (check its permissions, or point MUJOCO_DIR \
             at another MuJoCo 2.2.2 install)",
            header.display()
        )
    });
    if let Err(why) = header_version::check_header_version(&text) {
        panic!("mujoco-sys: {}: {why}.", header.display());
    }

    if let Some(dir) = &lib_dir {
        if !dir.is_dir() {
            panic!(
                "mujoco-sys: the MuJoCo library directory {} does not exist \
                 (set MUJOCO_LIB_DIR or MUJOCO_DIR to the prefix holding lib/libmujoco.so)",
                dir.display()
            );
        }
        println!("cargo:rustc-link-search=native={}", dir.display());
    }
    // Debian ships no mujoco.pc: link by name (the dev symlink libmujoco.so).
    println!("cargo:rustc-link-lib=dylib=mujoco");
    println!("cargo:include={}", include_root.display());

    // For the generator of the bindings: the header accepted above, and the include root of
    // an explicitly configured install (passed to clang with -I; empty for the system one).
    #[cfg(feature = "bindgen")]
    {
        let explicit_include = include_dir.is_some().then_some(include_root.as_path());
        println!("cargo:rustc-env=MUJOCO_SYS_HEADER={}", header.display());
        println!(
            "cargo:rustc-env=MUJOCO_SYS_EXPLICIT_INCLUDE={}",
            explicit_include.map_or(String::new(), |p| p.display().to_string())
        );
    }
}
