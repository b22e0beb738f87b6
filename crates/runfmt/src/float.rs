//! JSON has no infinities or NaN; `serde_json` would write them as `null` and then refuse to
//! read its own file. Fields that may legitimately hold one (a mean over episodes of which one
//! went unstable is −∞) go through this module: finite values as numbers, the others as the
//! strings `"inf"`, `"-inf"` and `"NaN"`, so every file round-trips bit for bit.
//!
//! Use as `#[serde(with = "runfmt::float")]` on an `f64` field.

use serde::{de, Deserializer, Serializer};

/// Serialise an `f64`, non-finite values as strings.
///
/// # Errors
/// Whatever the serializer reports.
pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    if v.is_finite() {
        s.serialize_f64(*v)
    } else if v.is_nan() {
        s.serialize_str("NaN")
    } else if *v > 0.0 {
        s.serialize_str("inf")
    } else {
        s.serialize_str("-inf")
    }
}

/// Deserialise an `f64` written by [`serialize`] (a number or one of the three strings).
///
/// # Errors
/// Anything else.
pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    struct V;
    impl de::Visitor<'_> for V {
        type Value = f64;
        fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str("a number, or \"inf\", \"-inf\" or \"NaN\"")
        }
        fn visit_f64<E: de::Error>(self, v: f64) -> Result<f64, E> {
            Ok(v)
        }
        fn visit_i64<E: de::Error>(self, v: i64) -> Result<f64, E> {
            Ok(v as f64)
        }
        fn visit_u64<E: de::Error>(self, v: u64) -> Result<f64, E> {
            Ok(v as f64)
        }
        fn visit_str<E: de::Error>(self, v: &str) -> Result<f64, E> {
            match v {
                "inf" => Ok(f64::INFINITY),
                "-inf" => Ok(f64::NEG_INFINITY),
                "NaN" => Ok(f64::NAN),
                _ => Err(E::invalid_value(de::Unexpected::Str(v), &self)),
            }
        }
    }
    d.deserialize_any(V)
}
