//! `cargo xtask slurm up|down|status`: the single-node Slurm cluster of `testbed::slurm` in
//! `target/slurm-cluster/`, for the cluster tests (`crates/cli/tests/slurm.rs`, run by `cargo
//! xtask test`); `up` installs Debian's Slurm and munge first when they are missing. The client
//! commands find it through `SLURM_CONF=target/slurm-cluster/slurm.conf`.
use std::path::{Path, PathBuf};

use anyhow::{bail, Result};
use testbed::slurm::{self, Cluster};

use crate::deps;

/// `cargo xtask slurm`.
#[derive(Debug, Clone, Copy, clap::Subcommand)]
pub enum SlurmCmd {
    /// Install Slurm and munge when missing, start munged, slurmctld and slurmd in
    /// target/slurm-cluster and wait until the node is idle.
    Up,
    /// Cancel the cluster's jobs and stop the daemons `up` started (by their pid files).
    Down,
    /// Which daemons run, the node and the queue.
    Status,
}

fn dir() -> PathBuf {
    crate::target_dir().join("slurm-cluster")
}

pub fn main(cmd: SlurmCmd) -> Result<()> {
    match cmd {
        SlurmCmd::Up => start()?.keep_running(),
        SlurmCmd::Down => eprintln!("{}", slurm::stop(&dir())?),
        SlurmCmd::Status => println!("{}", slurm::status(&dir())?),
    }
    Ok(())
}

/// Install Slurm and munge when missing, then start the cluster (or find it up).
fn start() -> Result<Cluster> {
    if !deps::is_root() {
        bail!(
            "the test cluster's daemons run as root: run this as root (or leave the cluster \
             tests out: `cargo xtask test --no-cluster`)"
        );
    }
    deps::ensure_slurm()?;
    let cluster = Cluster::start(dir())?;
    eprintln!("== {}", cluster.startup());
    if cluster.startup().already_up {
        println!("{}", slurm::status(&dir())?);
    }
    Ok(cluster)
}

/// Bring the cluster up, run `f` with its `slurm.conf`, and take the cluster down again
/// whatever `f` returned.
pub fn with_cluster(f: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    let cluster = start()?;
    let result = f(&cluster.conf());
    let down = cluster.stop().map(|s| eprintln!("{s}"));
    result.and(down.map_err(Into::into))
}
