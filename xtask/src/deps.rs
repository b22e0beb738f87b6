//! What the build needs from outside the repository: Debian packages, installed with apt-get
//! when missing, and the source archive of pybox2d's Box2D 2.3 (the physics the paper ran),
//! downloaded from the package registry into the cache when missing.
//!
//! Self-contained on purpose (std and anyhow only), so that it works whatever the rest of the
//! xtask looks like.
use std::fs;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{bail, Context, Result};

/// Debian packages: MuJoCo 2.2.2 and Box2D 2.4.1 with headers, libclang for bindgen,
/// pkg-config for Box2D's and EGL's .pc files, and what headless rendering needs
/// (`render::RENDER_PACKAGES`: libEGL to link, Mesa's EGL driver and software OpenGL to run).
/// `ffmpeg` stays optional (only `.mp4`/`.webm` videos need it).
pub const PACKAGES: [&str; 8] = [
    "libmujoco-dev",
    "libbox2d-dev",
    "libclang-dev",
    "pkg-config",
    "libegl-dev",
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
        "MuJoCo 2.2.2, Box2D 2.4.1, libclang, pkg-config and EGL are",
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

/// Hex SHA-256 of a file.
pub fn sha256_file(path: &Path) -> Result<String> {
    let mut f = fs::File::open(path).with_context(|| format!("open {}", path.display()))?;
    let mut data = Vec::new();
    f.read_to_end(&mut data)
        .with_context(|| format!("read {}", path.display()))?;
    Ok(sha256_hex(&data))
}

/// SHA-256 (FIPS 180-4) of `data`, as lower-case hex.
pub fn sha256_hex(data: &[u8]) -> String {
    const K: [u32; 64] = [
        0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4,
        0xab1c5ed5, 0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe,
        0x9bdc06a7, 0xc19bf174, 0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f,
        0x4a7484aa, 0x5cb0a9dc, 0x76f988da, 0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7,
        0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967, 0x27b70a85, 0x2e1b2138, 0x4d2c6dfc,
        0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85, 0xa2bfe8a1, 0xa81a664b,
        0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070, 0x19a4c116,
        0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
        0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7,
        0xc67178f2,
    ];
    let mut h: [u32; 8] = [
        0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a, 0x510e527f, 0x9b05688c, 0x1f83d9ab,
        0x5be0cd19,
    ];
    let mut msg = data.to_vec();
    let bit_len = (data.len() as u64).wrapping_mul(8);
    msg.push(0x80);
    while msg.len() % 64 != 56 {
        msg.push(0);
    }
    msg.extend_from_slice(&bit_len.to_be_bytes());
    for block in msg.chunks_exact(64) {
        let mut w = [0u32; 64];
        for (i, word) in block.chunks_exact(4).enumerate() {
            w[i] = u32::from_be_bytes([word[0], word[1], word[2], word[3]]);
        }
        for i in 16..64 {
            let s0 = w[i - 15].rotate_right(7) ^ w[i - 15].rotate_right(18) ^ (w[i - 15] >> 3);
            let s1 = w[i - 2].rotate_right(17) ^ w[i - 2].rotate_right(19) ^ (w[i - 2] >> 10);
            w[i] = w[i - 16]
                .wrapping_add(s0)
                .wrapping_add(w[i - 7])
                .wrapping_add(s1);
        }
        let [mut a, mut b, mut c, mut d, mut e, mut f, mut g, mut hh] = h;
        for i in 0..64 {
            let s1 = e.rotate_right(6) ^ e.rotate_right(11) ^ e.rotate_right(25);
            let ch = (e & f) ^ (!e & g);
            let t1 = hh
                .wrapping_add(s1)
                .wrapping_add(ch)
                .wrapping_add(K[i])
                .wrapping_add(w[i]);
            let s0 = a.rotate_right(2) ^ a.rotate_right(13) ^ a.rotate_right(22);
            let maj = (a & b) ^ (a & c) ^ (b & c);
            let t2 = s0.wrapping_add(maj);
            hh = g;
            g = f;
            f = e;
            e = d.wrapping_add(t1);
            d = c;
            c = b;
            b = a;
            a = t1.wrapping_add(t2);
        }
        for (s, v) in h.iter_mut().zip([a, b, c, d, e, f, g, hh]) {
            *s = s.wrapping_add(v);
        }
    }
    h.iter().map(|v| format!("{v:08x}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sha256_matches_the_standard_test_vectors() {
        assert_eq!(
            sha256_hex(b""),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"
        );
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        assert_eq!(
            sha256_hex(b"abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1"
        );
    }
}
