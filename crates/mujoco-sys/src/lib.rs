//! `mujoco-sys`: raw FFI bindings to the MuJoCo 2.2.2 C library, nothing more.
//!
//! The bindings were generated once by bindgen from Debian's `libmujoco-dev` 2.2.2 headers and
//! are committed (`src/bindings.rs`), so a build needs no libclang; the build script still finds
//! the installed `mujoco/mujoco.h` and refuses any header whose `mjVERSION_HEADER` is not 222.
//! `cargo xtask bindings` regenerates them (through this crate's `mujoco-sys-bindings` binary,
//! built with the `bindgen` feature; the library never uses bindgen), and
//! `cargo xtask bindings --check` fails if the committed file differs from what the installed
//! headers give. They cover the `mj_*` and `mju_*` functions, the abstract visualisation
//! (`mjv_*`) and OpenGL rendering (`mjr_*`) functions, the `mj*` types and constants and the
//! global `mju_user_*` / `mjcb_*` hooks; the UI API (`mjui_*`) is left out. `mjt*` enums are
//! Rust enums; struct fields holding enum values stay `c_int`.
//!
//! `libmujoco` itself links no OpenGL library: the `mjr_*` functions load OpenGL through the
//! context current on the calling thread (via `eglGetProcAddress` / `OSMesaGetProcAddress` found
//! in the process), so a caller creates and makes current a GL context before
//! `mjr_makeContext`; the `render` crate does that with EGL.
//!
//! Linking: `-lmujoco` by name (Debian ships no pkg-config file). Set `MUJOCO_DIR` (a prefix
//! with `include/` and `lib/`) or `MUJOCO_INCLUDE_DIR` / `MUJOCO_LIB_DIR` for another install.
//!
//! Everything here is `unsafe`; the safe layer is the `generalist-mujoco` crate.
#![allow(non_upper_case_globals, non_camel_case_types, non_snake_case)]
#![allow(clippy::all)]
#![allow(rustdoc::all)]

pub use bindings::*;

/// The generated bindings (the committed file). Their only unsafe blocks are the `Default` impls bindgen derives
/// for the C structs, which zero the struct's bytes: sound because bindgen derives `Default`
/// only for plain C data (integers, floats, raw pointers, arrays and unions of them, no
/// references, `NonNull` or Rust enums), for which all-zero bytes are a valid value, the
/// same a C caller's `memset(&s, 0, sizeof s)` relies on. Being generated, they carry no
/// safety comments of their own.
#[allow(clippy::undocumented_unsafe_blocks)]
mod bindings {
    include!("bindings.rs");
}

// The bindings are those of the header the build script accepted.
const _: () = assert!(
    mjVERSION_HEADER == 222,
    "the bindings are not MuJoCo 2.2.2's"
);

/// The header version parser the build script uses, compiled here for its unit tests.
#[cfg(test)]
#[path = "../header_version.rs"]
mod header_version;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_and_library_agree() {
        // SAFETY: mj_version takes no arguments and only returns a constant.
        let v = unsafe { mj_version() };
        assert_eq!(v, mjVERSION_HEADER as i32);
    }

    #[test]
    fn vfs_is_the_size_native_md_measured() {
        assert_eq!(std::mem::size_of::<mjVFS>(), 2_024_008);
        assert_eq!(std::mem::size_of::<mjtNum>(), 8);
    }
}
