//! JSON reading and writing shared by the JSON files: the format probe, key paths in errors,
//! the canonical form behind configuration hashes.

use std::path::Path;

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::{atomic, Error, FORMAT};

#[derive(Deserialize)]
struct Probe {
    format: Option<u32>,
}

/// Parse `bytes` as a `T` of this build's format, with the key path of any error.
///
/// # Errors
/// [`Error::Version`] for another format, [`Error::Malformed`] otherwise.
pub(crate) fn parse<T: DeserializeOwned>(path: &Path, bytes: &[u8]) -> Result<T, Error> {
    let text = std::str::from_utf8(bytes)
        .map_err(|e| Error::malformed(path, format!("not UTF-8 text ({e})")))?;
    if let Ok(Probe {
        format: Some(found),
    }) = serde_json::from_str::<Probe>(text)
    {
        check_format(path, found)?;
    }
    let de = &mut serde_json::Deserializer::from_str(text);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let at = e.path().to_string();
        let inner = e.into_inner();
        if at.is_empty() || at == "." {
            Error::malformed(path, inner)
        } else {
            Error::malformed(path, format!("at `{at}`: {inner}"))
        }
    })
}

/// Refuse a format this build does not read.
pub(crate) fn check_format(path: &Path, found: u32) -> Result<(), Error> {
    if found == FORMAT {
        return Ok(());
    }
    Err(Error::Version {
        path: path.to_path_buf(),
        found,
        expected: FORMAT,
        hint: if found > FORMAT {
            "it was written by a newer generalist; use that version"
        } else {
            "it was written by an older generalist; use that version to finish or read it"
        },
    })
}

/// Read and parse a JSON file.
///
/// # Errors
/// As [`atomic::read`] and [`parse`].
pub(crate) fn read<T: DeserializeOwned>(path: &Path, hint: &str) -> Result<T, Error> {
    let bytes = atomic::read(path, hint)?;
    parse(path, &bytes)
}

/// Write `value` as pretty JSON, atomically.
///
/// # Errors
/// [`Error::Invalid`] if it cannot be represented (never for this crate's types),
/// [`Error::Io`] if the write fails.
pub(crate) fn write<T: Serialize>(path: &Path, value: &T) -> Result<(), Error> {
    let mut text = serde_json::to_string_pretty(value)
        .map_err(|e| Error::invalid(path, format!("cannot be written as JSON: {e}")))?;
    text.push('\n');
    atomic::write_atomic(path, text.as_bytes())
}

/// `value` as canonical JSON: compact, object keys sorted at every level. Two equal
/// configurations give the same text whatever their field order.
///
/// # Errors
/// When `value` does not serialise to JSON.
pub fn canonical<T: Serialize>(value: &T) -> Result<String, serde_json::Error> {
    fn sort(v: serde_json::Value) -> serde_json::Value {
        match v {
            serde_json::Value::Object(m) => {
                let mut entries: Vec<(String, serde_json::Value)> = m.into_iter().collect();
                entries.sort_by(|a, b| a.0.cmp(&b.0));
                serde_json::Value::Object(entries.into_iter().map(|(k, v)| (k, sort(v))).collect())
            }
            serde_json::Value::Array(a) => {
                serde_json::Value::Array(a.into_iter().map(sort).collect())
            }
            other => other,
        }
    }
    serde_json::to_string(&sort(serde_json::to_value(value)?))
}

/// SHA-256 of the canonical JSON of `value`, hex (64 characters): the configuration hash of
/// manifests, checkpoints and `runs.csv`.
///
/// # Errors
/// When `value` does not serialise to JSON.
pub fn config_hash<T: Serialize>(value: &T) -> Result<String, serde_json::Error> {
    Ok(hex(&Sha256::digest(canonical(value)?.as_bytes())))
}

pub(crate) fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}
