//! Generates the MuJoCo bindings from the installed `mujoco/mujoco.h` and links `libmujoco`.
//!
//! Knobs (each re-runs the script when changed):
//! - `MUJOCO_DIR`: an install prefix holding `include/mujoco/mujoco.h` and `lib/libmujoco.so`;
//! - `MUJOCO_INCLUDE_DIR` / `MUJOCO_LIB_DIR`: the two directories separately (they win over
//!   `MUJOCO_DIR`).
//!
//! Without them the system paths are used (Debian: `apt-get install libmujoco-dev libclang-dev`).

use std::env;
use std::path::{Path, PathBuf};

/// The MuJoCo version these bindings are written for (`mjVERSION_HEADER`).
const EXPECTED_VERSION: i64 = 222;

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
    println!("cargo:rerun-if-env-changed=DOCS_RS");
    if env::var_os("DOCS_RS").is_some() {
        // docs.rs has no MuJoCo: emit empty bindings so the crate documents.
        let out = PathBuf::from(env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
        std::fs::write(out.join("bindings.rs"), "").expect("write empty bindings");
        return;
    }

    let prefix = env_path("MUJOCO_DIR");
    let include_dir =
        env_path("MUJOCO_INCLUDE_DIR").or_else(|| prefix.as_ref().map(|p| p.join("include")));
    let lib_dir = env_path("MUJOCO_LIB_DIR").or_else(|| prefix.as_ref().map(|p| p.join("lib")));

    // Find the header before bindgen does, to fail with a useful message.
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
             Install MuJoCo 2.2.2 and libclang: `apt-get install libmujoco-dev libclang-dev`,\n\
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

    let mut builder = bindgen::Builder::default()
        .header("wrapper.h")
        .allowlist_function("mj_.*")
        .allowlist_function("mju_.*")
        // Abstract visualisation (scene, camera) and OpenGL rendering, for offscreen pictures.
        // libmujoco does not link OpenGL: `mjr_*` find it through the GL context current on the
        // calling thread, which the caller must create first (the `render` crate uses EGL).
        .allowlist_function("mjv_.*")
        .allowlist_function("mjr_.*")
        .allowlist_type("mj.*")
        .allowlist_var("mj[A-Z].*")
        .allowlist_var("mju_user_.*")
        .allowlist_var("mjcb_.*")
        // The interactive UI stays out: nothing here opens a window.
        .blocklist_function("mjui_.*")
        .rustified_enum("mjt.*")
        .derive_default(true)
        .layout_tests(true)
        .size_t_is_usize(true)
        .parse_callbacks(Box::new(bindgen::CargoCallbacks::new()));
    if include_dir.is_some() {
        // Only for an explicit install: adding a system dir with -I can reorder libc's headers.
        builder = builder.clang_arg(format!("-I{}", include_root.display()));
    }
    let bindings = builder.generate().unwrap_or_else(|e| {
        panic!(
            "mujoco-sys: bindgen failed on {}: {e}.\n\
             bindgen needs libclang: `apt-get install libclang-dev` (and libmujoco-dev).",
            header.display()
        )
    });
    let text = bindings.to_string();
    check_version(&text, &header);
    let out = PathBuf::from(env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    std::fs::write(out.join("bindings.rs"), text).expect("write bindings.rs");
}

/// Refuse any header other than MuJoCo 2.2.2: the safe layer relies on its API and semantics.
fn check_version(bindings: &str, header: &Path) {
    let found = bindings
        .lines()
        .find_map(|l| l.trim().strip_prefix("pub const mjVERSION_HEADER: u32 = "))
        .and_then(|rest| rest.trim_end_matches(';').trim().parse::<i64>().ok());
    match found {
        Some(EXPECTED_VERSION) => {}
        Some(v) => panic!(
            "mujoco-sys: {} declares mjVERSION_HEADER = {v}, but this crate supports MuJoCo 2.2.2 \
             ({EXPECTED_VERSION}) only. Install Debian's libmujoco-dev 2.2.2 or point MUJOCO_DIR \
             at a 2.2.2 install.",
            header.display()
        ),
        None => panic!(
            "mujoco-sys: no mjVERSION_HEADER in {}: is it really MuJoCo's header?",
            header.display()
        ),
    }
}
