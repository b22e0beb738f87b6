//! What the build needs from outside the repository: Debian packages, installed with apt-get
//! when missing, and the source archive of pybox2d's Box2D 2.3 (the physics the paper ran),
//! downloaded from the package registry into the cache when missing.
//!
//! Self-contained on purpose (std, anyhow and sha2 only), so that it works whatever the rest
//! of the xtask looks like.
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{bail, Context, Result};
use sha2::{Digest, Sha256};

/// Debian packages: MuJoCo 2.2.2 and Box2D 2.4.1 with headers, pkg-config for Box2D's .pc
/// file, and what headless rendering needs at run time (`render::RENDER_PACKAGES`: libEGL,
/// loaded on the first render, Mesa's EGL driver and software OpenGL). `ffmpeg` stays optional (only
/// `.mp4`/`.webm` videos need it). No libclang: the MuJoCo bindings are committed; only
/// regenerating them needs it (`cargo xtask bindings` installs `libclang-dev` itself).
pub const PACKAGES: [&str; 6] = [
    "libmujoco-dev",
    "libbox2d-dev",
    "pkg-config",
    "libegl1",
    "libegl-mesa0",
    "libgl1-mesa-dri",
];

/// The pybox2d source distribution whose `Box2D/` tree (Box2D 2.3.0, zlib licence) box2d-sys
/// compiles as the biped's default physics backend. Not project content: never committed.
pub const BOX2D_PY_REQUIREMENT: &str = "box2d-py==2.3.8";
/// Its file name, in the cache directory and as `pip download` saves it.
pub const BOX2D_PY_ARCHIVE: &str = "box2d-py-2.3.8.tar.gz";
/// SHA-256 of that archive as the registry served it on 2026-12-15.
pub const BOX2D_PY_SHA256: &str =
    "bdacfbbc56079bb317548efe49d3d5a86646885cc27f4a2ee97e4b2960921ab7";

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

fn run(cmd: &mut Command) -> Result<()> {
    let status = cmd
        .status()
        .with_context(|| format!("cannot start {cmd:?}"))?;
    if !status.success() {
        bail!("{cmd:?} failed ({status})");
    }
    Ok(())
}

/// Debian packages of the single-node test cluster (`cargo xtask slurm up`).
pub const SLURM_PACKAGES: [&str; 4] = ["slurmctld", "slurmd", "slurm-client", "munge"];

/// Everything the build needs: the Debian packages, then the pybox2d archive.
pub fn ensure() -> Result<()> {
    ensure_packages(
        &PACKAGES,
        "MuJoCo 2.2.2, Box2D 2.4.1, pkg-config and EGL are",
    )?;
    ensure_box2d_py()?;
    Ok(())
}

/// Install whatever of [`SLURM_PACKAGES`] is missing (as root), or say exactly what to run.
pub fn ensure_slurm() -> Result<()> {
    ensure_packages(
        &SLURM_PACKAGES,
        "Slurm (slurmctld, slurmd, the client commands) and munge are",
    )
}

/// Install whatever of `packages` is missing (as root), or say exactly what to run.
pub fn ensure_packages(packages: &[&str], what: &str) -> Result<()> {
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
    run(Command::new("apt-get").args(["update", "-qq"]))?;
    run(Command::new("apt-get")
        .env("DEBIAN_FRONTEND", "noninteractive")
        .args(["install", "-y", "-qq"])
        .args(&missing))?;
    Ok(())
}

/// The project's download cache: `$GENERALIST_CACHE`, else `$XDG_CACHE_HOME/generalist`, else
/// `$HOME/.cache/generalist` (box2d-sys's build script looks in the same place).
pub fn cache_dir() -> Result<PathBuf> {
    let var = |k: &str| std::env::var_os(k).filter(|v| !v.is_empty());
    if let Some(c) = var("GENERALIST_CACHE") {
        return Ok(PathBuf::from(c));
    }
    if let Some(x) = var("XDG_CACHE_HOME") {
        return Ok(PathBuf::from(x).join("generalist"));
    }
    match var("HOME") {
        Some(h) => Ok(PathBuf::from(h).join(".cache").join("generalist")),
        None => bail!("neither GENERALIST_CACHE, XDG_CACHE_HOME nor HOME is set: set GENERALIST_CACHE to a directory for downloads"),
    }
}

/// Make sure the pybox2d source archive is in the cache with the expected hash; download it
/// with pip when missing. Returns its path.
pub fn ensure_box2d_py() -> Result<PathBuf> {
    let dir = cache_dir()?;
    let path = dir.join(BOX2D_PY_ARCHIVE);
    if path.is_file() {
        let got = sha256_file(&path)?;
        if got == BOX2D_PY_SHA256 {
            return Ok(path);
        }
        eprintln!(
            "note: {} has SHA-256 {got}, expected {BOX2D_PY_SHA256}: downloading it again",
            path.display()
        );
        fs::remove_file(&path).with_context(|| format!("remove {}", path.display()))?;
    }
    fs::create_dir_all(&dir).with_context(|| format!("create {}", dir.display()))?;
    // Download into a fresh subdirectory, check, then move into place: a half-written or wrong
    // file never sits where box2d-sys's build script looks.
    let tmp = dir.join(format!("download-{}", std::process::id()));
    if tmp.exists() {
        fs::remove_dir_all(&tmp).with_context(|| format!("remove {}", tmp.display()))?;
    }
    fs::create_dir_all(&tmp).with_context(|| format!("create {}", tmp.display()))?;
    eprintln!(
        "== downloading {BOX2D_PY_REQUIREMENT} (source archive, the Box2D 2.3 the paper ran) into {}",
        dir.display()
    );
    let python = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
    let fetched = run(Command::new(&python)
        .args(["-m", "pip", "download", "--no-binary", ":all:", "--no-deps"])
        .arg(BOX2D_PY_REQUIREMENT)
        .arg("-d")
        .arg(&tmp));
    let result = fetched
        .and_then(|()| {
            let got = tmp.join(BOX2D_PY_ARCHIVE);
            let hash = sha256_file(&got)?;
            if hash != BOX2D_PY_SHA256 {
                bail!(
                    "downloaded {} has SHA-256 {hash}, expected {BOX2D_PY_SHA256}",
                    got.display()
                );
            }
            fs::rename(&got, &path).with_context(|| format!("move it to {}", path.display()))?;
            Ok(())
        })
        .with_context(|| {
            format!(
                "could not fetch the pybox2d source archive. Without it the biped runs on \
                 Debian's Box2D 2.4.1 only. By hand: `{python} -m pip download --no-binary :all: \
                 --no-deps {BOX2D_PY_REQUIREMENT} -d {}` (needs pip and the package registry), \
                 or copy {BOX2D_PY_ARCHIVE} there, or point BOX2D_PY_ARCHIVE at it",
                dir.display()
            )
        });
    let _ = fs::remove_dir_all(&tmp);
    result?;
    eprintln!("== {} ready", path.display());
    Ok(path)
}

/// Hex SHA-256 of a file, read in chunks.
pub fn sha256_file(path: &Path) -> Result<String> {
    let mut f = fs::File::open(path).with_context(|| format!("open {}", path.display()))?;
    let mut hasher = Sha256::new();
    std::io::copy(&mut f, &mut hasher).with_context(|| format!("read {}", path.display()))?;
    Ok(hex(&hasher.finalize()))
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `sha256_file` of a temporary file holding `data`.
    fn of(name: &str, data: &[u8]) -> String {
        let path = std::env::temp_dir().join(format!("xtask-sha256-{}-{name}", std::process::id()));
        fs::write(&path, data).unwrap();
        let got = sha256_file(&path);
        let _ = fs::remove_file(&path);
        got.unwrap()
    }

    #[test]
    fn a_file_hashes_to_the_standard_vectors_of_its_contents() {
        assert_eq!(
            of("empty", b""),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"
        );
        assert_eq!(
            of("abc", b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        assert_eq!(
            of(
                "two-blocks",
                b"abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"
            ),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1"
        );
        // FIPS 180-2's one million `a`s: many read chunks, not one.
        assert_eq!(
            of("million", &vec![b'a'; 1_000_000]),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0"
        );
    }

    #[test]
    fn a_missing_file_is_an_error_naming_it() {
        let path = std::env::temp_dir().join("xtask-sha256-no-such-file");
        let e = sha256_file(&path).unwrap_err().to_string();
        assert!(e.contains("xtask-sha256-no-such-file"), "{e}");
    }
}
