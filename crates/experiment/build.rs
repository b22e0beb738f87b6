//! Records the build facts that run manifests report: the git revision (with `-dirty` for an
//! edited tree), the toolchain, the profile. (The simulators report their own linked versions
//! at run time.)
#[path = "build_facts.rs"]
mod build_facts;

use std::path::PathBuf;
use std::process::Command;

fn main() {
    let dir = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_default());
    let facts = build_facts::facts(&dir);
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let rustc_version = build_facts::output(Command::new(rustc).arg("--version"))
        .unwrap_or_else(|| "unknown".into());
    let profile = std::env::var("PROFILE").unwrap_or_else(|_| "unknown".into());
    println!("cargo:rustc-env=GENERALIST_GIT={}", facts.git);
    println!("cargo:rustc-env=GENERALIST_RUSTC={rustc_version}");
    println!("cargo:rustc-env=GENERALIST_PROFILE={profile}");
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=build_facts.rs");
    for p in &facts.rerun_if_changed {
        println!("cargo:rerun-if-changed={}", p.display());
    }
}
