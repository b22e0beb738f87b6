//! `checkpoint.bin`: everything a run needs to continue exactly where it stopped, and nothing
//! that can be derived (the configuration is the manifest's; the network, the learning cells
//! and the compiled bodies follow from it).
//!
//! Layout (all integers little-endian):
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic `GENCKPT` + `\n` |
//! | 4 | format version ([`FORMAT`]) |
//! | 32 | SHA-256 of the run's configuration (the manifest's `config_hash`) |
//! | 8 | payload length n |
//! | 32 | SHA-256 of the payload |
//! | n | payload: [`Checkpoint`] in `postcard` (floats as their raw IEEE-754 bits, so −∞ and NaN round-trip) |
//!
//! A damaged file (truncated, a flipped bit, another run's checkpoint) is an error naming the
//! file, never a panic and never a silently different run.

use std::path::Path;

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::{atomic, json, paths, Error, FORMAT};

const MAGIC: &[u8; 8] = b"GENCKPT\n";
const HEADER: usize = 8 + 4 + 32 + 8 + 32;

/// The state of a run between two generations, generic over the optimiser state `S`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint<S> {
    /// Wall time of the run so far (all invocations), in milliseconds.
    pub wall_ms: f64,
    /// Unstable episodes so far.
    pub unstable_episodes: u64,
    /// Environment steps so far.
    pub env_steps: u64,
    /// Rows of `generations.csv` this state has seen.
    pub generations_logged: usize,
    /// The optimiser state.
    pub state: S,
}

fn unhex(hash: &str) -> Option<[u8; 32]> {
    if hash.len() != 64 {
        return None;
    }
    let mut out = [0u8; 32];
    for (k, o) in out.iter_mut().enumerate() {
        *o = u8::from_str_radix(hash.get(2 * k..2 * k + 2)?, 16).ok()?;
    }
    Some(out)
}

impl<S: Serialize + DeserializeOwned> Checkpoint<S> {
    /// The file's bytes, for the run whose configuration hash is `config_hash`.
    ///
    /// # Errors
    /// [`Error::Invalid`] when the state cannot be encoded or the hash is not 64 hex digits.
    pub fn encode(&self, config_hash: &str) -> Result<Vec<u8>, Error> {
        let path = Path::new(paths::CHECKPOINT);
        let payload = postcard::to_stdvec(self)
            .map_err(|e| Error::invalid(path, format!("cannot encode the state: {e}")))?;
        let hash = unhex(config_hash)
            .ok_or_else(|| Error::invalid(path, "the configuration hash is not SHA-256 hex"))?;
        let mut out = Vec::with_capacity(HEADER + payload.len());
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&FORMAT.to_le_bytes());
        out.extend_from_slice(&hash);
        out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        out.extend_from_slice(&Sha256::digest(&payload));
        out.extend_from_slice(&payload);
        Ok(out)
    }

    /// Decode `bytes` read from `path`, checking the magic, the version, the configuration
    /// hash against `config_hash` (the manifest's) and the payload checksum.
    ///
    /// # Errors
    /// [`Error::Version`] or [`Error::Invalid`] saying which check failed.
    pub fn decode(path: &Path, bytes: &[u8], config_hash: &str) -> Result<Self, Error> {
        let bad = |m: &str| Err(Error::invalid(path, m.to_string()));
        if bytes.len() < HEADER || &bytes[..8] != MAGIC {
            return bad("not a generalist checkpoint (bad magic or truncated header)");
        }
        let le32 = |b: &[u8]| u32::from_le_bytes([b[0], b[1], b[2], b[3]]);
        json::check_format(path, le32(&bytes[8..12]))?;
        let want = unhex(config_hash).unwrap_or_default();
        if bytes[12..44] != want {
            return bad("belongs to another configuration than this run's manifest");
        }
        let mut len = [0u8; 8];
        len.copy_from_slice(&bytes[44..52]);
        let len = u64::from_le_bytes(len);
        let payload = &bytes[HEADER..];
        if payload.len() as u64 != len {
            return bad("truncated or padded (payload length differs from the header)");
        }
        if Sha256::digest(payload)[..] != bytes[52..84] {
            return bad("checksum mismatch: the file is damaged");
        }
        postcard::from_bytes(payload)
            .map_err(|e| Error::invalid(path, format!("payload does not decode: {e}")))
    }

    /// Write `RUN/checkpoint.bin` atomically; returns its size in bytes.
    ///
    /// # Errors
    /// As [`encode`](Self::encode), and [`Error::Io`].
    pub fn write(&self, run: &Path, config_hash: &str) -> Result<usize, Error> {
        let bytes = self.encode(config_hash)?;
        atomic::write_atomic(&run.join(paths::CHECKPOINT), &bytes)?;
        Ok(bytes.len())
    }

    /// Read `RUN/checkpoint.bin`.
    ///
    /// # Errors
    /// [`Error::Missing`] (with a hint) or as [`decode`](Self::decode).
    pub fn read(run: &Path, config_hash: &str) -> Result<Self, Error> {
        let path = run.join(paths::CHECKPOINT);
        let hint = if run.join(paths::OLD_CHECKPOINT).exists() {
            "the run has a format-1 checkpoint.json: resume it with the generalist version that wrote it"
        } else {
            "nothing to resume from"
        };
        let bytes = atomic::read(&path, hint)?;
        Self::decode(&path, &bytes, config_hash)
    }
}

/// Remove `RUN/checkpoint.bin` (when the run is done).
///
/// # Errors
/// [`Error::Io`] other than "not found".
pub fn remove(run: &Path) -> Result<(), Error> {
    let path = run.join(paths::CHECKPOINT);
    match std::fs::remove_file(&path) {
        Ok(()) => atomic::sync_dir(run),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(Error::io(&path, e)),
    }
}
