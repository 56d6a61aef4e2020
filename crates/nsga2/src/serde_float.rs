//! Serde helpers for `f64` values that may be non-finite (infinite crowding distances, NaN
//! objectives a caller reported).
//!
//! Binary formats (`is_human_readable() == false`, e.g. bincode) get the raw `f64`, so a
//! checkpoint is bit-exact. Human-readable formats (e.g. JSON, which has no infinity or NaN)
//! get a number when finite and the strings `"inf"`, `"-inf"` or `"nan"` otherwise, so a
//! JSON checkpoint round-trips too (with `serde_json`'s `float_roundtrip`, finite values are
//! exact; every NaN comes back as the canonical quiet NaN).

use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::ser::{SerializeSeq, Serializer};
use std::fmt;

fn encode(x: f64) -> Option<&'static str> {
    if x.is_nan() {
        Some("nan")
    } else if x == f64::INFINITY {
        Some("inf")
    } else if x == f64::NEG_INFINITY {
        Some("-inf")
    } else {
        None
    }
}

fn decode<E: de::Error>(s: &str) -> Result<f64, E> {
    match s {
        "nan" => Ok(f64::NAN),
        "inf" => Ok(f64::INFINITY),
        "-inf" => Ok(f64::NEG_INFINITY),
        other => Err(E::custom(format!(
            "expected a number, \"inf\", \"-inf\" or \"nan\", got {other:?}"
        ))),
    }
}

struct Readable(f64);

impl serde::Serialize for Readable {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match encode(self.0) {
            Some(tag) => s.serialize_str(tag),
            None => s.serialize_f64(self.0),
        }
    }
}

struct ReadableVisitor;

impl Visitor<'_> for ReadableVisitor {
    type Value = f64;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a number or one of \"inf\", \"-inf\", \"nan\"")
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
        decode(v)
    }
}

impl<'de> serde::Deserialize<'de> for Readable {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(ReadableVisitor).map(Readable)
    }
}

/// `#[serde(with = "serde_float::scalar")]` for an `f64`.
pub mod scalar {
    use super::*;

    pub fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        if s.is_human_readable() {
            serde::Serialize::serialize(&Readable(*x), s)
        } else {
            s.serialize_f64(*x)
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        if d.is_human_readable() {
            <Readable as serde::Deserialize>::deserialize(d).map(|r| r.0)
        } else {
            <f64 as serde::Deserialize>::deserialize(d)
        }
    }
}

/// `#[serde(with = "serde_float::vec")]` for a `Vec<f64>`.
pub mod vec {
    use super::*;

    pub fn serialize<S: Serializer>(xs: &[f64], s: S) -> Result<S::Ok, S::Error> {
        let readable = s.is_human_readable();
        let mut seq = s.serialize_seq(Some(xs.len()))?;
        for &x in xs {
            if readable {
                seq.serialize_element(&Readable(x))?;
            } else {
                seq.serialize_element(&x)?;
            }
        }
        seq.end()
    }

    struct VecVisitor(bool);

    impl<'de> Visitor<'de> for VecVisitor {
        type Value = Vec<f64>;
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("a sequence of numbers")
        }
        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<f64>, A::Error> {
            let mut out = Vec::with_capacity(seq.size_hint().unwrap_or(0).min(1 << 16));
            if self.0 {
                while let Some(Readable(x)) = seq.next_element()? {
                    out.push(x);
                }
            } else {
                while let Some(x) = seq.next_element::<f64>()? {
                    out.push(x);
                }
            }
            Ok(out)
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
        let readable = d.is_human_readable();
        d.deserialize_seq(VecVisitor(readable))
    }
}
