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
    let value = serde_path_to_error::deserialize(&mut *de).map_err(|e| {
        let at = e.path().to_string();
        let inner = e.into_inner();
        if at.is_empty() || at == "." {
            Error::malformed(path, inner)
        } else {
            Error::malformed(path, format!("at `{at}`: {inner}"))
        }
    })?;
    // Strict: nothing but whitespace may follow the value.
    de.end().map_err(|e| {
        Error::malformed(
            path,
            format!(
                "data after the end of the JSON value ({e}): the file was damaged or appended to"
            ),
        )
    })?;
    Ok(value)
}

/// The largest JSON run file read (a manifest, an ensemble, a controller, a plan): anything
/// larger is damaged, and is refused before it is read into memory.
pub const MAX_JSON_BYTES: u64 = 256 << 20;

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
    if let Ok(m) = std::fs::metadata(path) {
        if m.len() > MAX_JSON_BYTES {
            return Err(Error::malformed(
                path,
                format!(
                    "is {} bytes, more than any run file can be ({MAX_JSON_BYTES}): it was \
                     damaged or appended to",
                    m.len()
                ),
            ));
        }
    }
    let bytes = atomic::read_run_file(path, hint, MAX_JSON_BYTES)?;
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
    Ok(canonical_value(&serde_json::to_value(value)?))
}

/// [`canonical`] of a JSON document, which always has one.
pub fn canonical_value(value: &serde_json::Value) -> String {
    fn sort(v: &serde_json::Value) -> serde_json::Value {
        match v {
            serde_json::Value::Object(m) => {
                let mut entries: Vec<(&String, &serde_json::Value)> = m.iter().collect();
                entries.sort_by(|a, b| a.0.cmp(b.0));
                serde_json::Value::Object(
                    entries
                        .into_iter()
                        .map(|(k, v)| (k.clone(), sort(v)))
                        .collect(),
                )
            }
            serde_json::Value::Array(a) => serde_json::Value::Array(a.iter().map(sort).collect()),
            other => other.clone(),
        }
    }
    // A `Value` always has a JSON text (its keys are strings): `Display` writes it compactly.
    sort(value).to_string()
}

/// SHA-256 of the canonical JSON of `value`, hex (64 characters): the configuration hash of
/// manifests, checkpoints and `runs.csv`.
///
/// # Errors
/// When `value` does not serialise to JSON.
pub fn config_hash<T: Serialize>(value: &T) -> Result<String, serde_json::Error> {
    Ok(config_hash_value(&serde_json::to_value(value)?))
}

/// [`config_hash`] of a JSON document, which always has one.
pub fn config_hash_value(value: &serde_json::Value) -> String {
    hex(&Sha256::digest(canonical_value(value).as_bytes()))
}

pub(crate) fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(test)]
mod strict_tests {
    use super::*;

    #[derive(Debug, Deserialize, PartialEq)]
    struct Small {
        a: u32,
    }

    #[test]
    fn trailing_data_and_oversized_files_are_refused_with_the_file_named() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.json");
        std::fs::write(&p, "{\"a\": 1}\n  \n").unwrap();
        assert_eq!(read::<Small>(&p, "").unwrap(), Small { a: 1 });
        for tail in ["garbage", "{}", "\0\0\0"] {
            std::fs::write(&p, format!("{{\"a\": 1}}\n{tail}")).unwrap();
            let e = read::<Small>(&p, "").unwrap_err().to_string();
            assert!(
                e.contains("x.json") && e.contains("after the end"),
                "{tail:?}: {e}"
            );
        }
        let f = std::fs::File::create(&p).unwrap();
        f.set_len(MAX_JSON_BYTES + 1).unwrap();
        let e = read::<Small>(&p, "").unwrap_err().to_string();
        assert!(e.contains("x.json") && e.contains("bytes"), "{e}");
    }
}
