//! System packages the build needs, installed with apt-get when missing.
use std::process::Command;

use anyhow::{bail, Result};

/// Debian packages: MuJoCo 2.2.2 and Box2D 2.4.1 with headers, libclang for bindgen,
/// pkg-config for Box2D's .pc file.
pub const PACKAGES: [&str; 4] = [
    "libmujoco-dev",
    "libbox2d-dev",
    "libclang-dev",
    "pkg-config",
];

fn installed(pkg: &str) -> bool {
    Command::new("dpkg-query")
        .args(["-W", "-f=${Status}", pkg])
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).contains("install ok installed"))
        .unwrap_or(false)
}

pub fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
        .unwrap_or(false)
}

/// Debian packages of the single-node test cluster (`cargo xtask slurm up`).
pub const SLURM_PACKAGES: [&str; 4] = ["slurmctld", "slurmd", "slurm-client", "munge"];

/// Install whatever of [`PACKAGES`] is missing (as root), or say exactly what to run.
pub fn ensure() -> Result<()> {
    ensure_packages(
        &PACKAGES,
        "MuJoCo 2.2.2, Box2D 2.4.1, libclang and pkg-config are",
    )
}

/// Install whatever of [`SLURM_PACKAGES`] is missing (as root), or say exactly what to run.
pub fn ensure_slurm() -> Result<()> {
    ensure_packages(
        &SLURM_PACKAGES,
        "Slurm (slurmctld, slurmd, the client commands) and munge are",
    )
}

fn ensure_packages(packages: &[&str], what: &str) -> Result<()> {
    if Command::new("dpkg-query")
        .arg("--version")
        .output()
        .is_err()
    {
        eprintln!("note: not a Debian system; make sure {what} installed");
        return Ok(());
    }
    let missing: Vec<&str> = packages.iter().copied().filter(|p| !installed(p)).collect();
    if missing.is_empty() {
        return Ok(());
    }
    let line = format!("apt-get update && apt-get install -y {}", missing.join(" "));
    if !is_root() {
        bail!(
            "missing system packages: {}\nrun as root: {line}",
            missing.join(", ")
        );
    }
    eprintln!("== installing {}", missing.join(" "));
    crate::run(Command::new("apt-get").args(["update", "-qq"]))?;
    crate::run(
        Command::new("apt-get")
            .env("DEBIAN_FRONTEND", "noninteractive")
            .args(["install", "-y", "-qq"])
            .args(&missing),
    )?;
    Ok(())
}
