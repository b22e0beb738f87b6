//! Links `libEGL` (EGL 1.5), through which the MuJoCo panels get an offscreen OpenGL context.
//!
//! The EGL calls are `khronos-egl`'s, with its `static` feature: its entry points are resolved
//! at link time, against the library linked here. Its own pkg-config probe is off
//! (`no-pkg-config`): it would panic without saying what to install, and knows no
//! `EGL_LIB_DIR`. `libmujoco` links no OpenGL either: it finds `eglGetProcAddress` in the
//! process, which linking libEGL into the binary guarantees.
//!
//! Found with pkg-config (`egl.pc`, Debian package `libegl-dev`); set `EGL_LIB_DIR` to a
//! directory holding `libEGL.so` to skip pkg-config.

use std::env;

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=DOCS_RS");
    println!("cargo:rerun-if-env-changed=EGL_LIB_DIR");
    if env::var_os("DOCS_RS").is_some() {
        return;
    }
    if let Some(dir) = env::var_os("EGL_LIB_DIR").filter(|d| !d.is_empty()) {
        let dir = std::path::PathBuf::from(dir);
        if !dir.join("libEGL.so").exists() {
            panic!(
                "render: EGL_LIB_DIR={} holds no libEGL.so (Debian: `apt-get install libegl-dev`)",
                dir.display()
            );
        }
        println!("cargo:rustc-link-search=native={}", dir.display());
        println!("cargo:rustc-link-lib=dylib=EGL");
        return;
    }
    if let Err(e) = pkg_config::Config::new()
        // eglGetPlatformDisplay is EGL 1.5 (libglvnd's libEGL has it).
        .atleast_version("1.5")
        .probe("egl")
    {
        panic!(
            "render: cannot find libEGL through pkg-config ({e}).\n\
             Rendering MuJoCo bodies offscreen needs EGL with Mesa's software renderer.\n\
             Debian: `apt-get install libegl-dev libegl1 libegl-mesa0 libgl1-mesa-dri` \
             (or `cargo xtask deps`), or set EGL_LIB_DIR to a directory holding libEGL.so."
        );
    }
}
