//! `cargo xtask study` and `cargo xtask report` (issue 5).
use anyhow::{bail, Result};

pub fn main(_args: &[String]) -> Result<()> {
    bail!("`cargo xtask study` is not available yet")
}

pub fn report_cmd(_args: &[String]) -> Result<()> {
    bail!("`cargo xtask report` is not available yet")
}
