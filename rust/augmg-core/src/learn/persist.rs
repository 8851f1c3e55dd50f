//! Versioned binary model files in the project's one container ([`crate::container`]): the
//! model kind, a format version, a CRC-32 and the model in `postcard` (compact serde)
//! encoding. Files of the two earlier layouts (magic `AUGMG\x01` with a checksum of the body
//! only, and `AUGMG\0` without a checksum) still load.
// Readers of user files and the walk code: no unwrap, expect or panic (issue 18's audit).
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

use super::LearnError;
use crate::container::{self, Refusal};
use serde::{de::DeserializeOwned, Serialize};

/// A model saved on its own in the container, checked when it loads.
pub trait Saved: Serialize + DeserializeOwned {
    /// The container's kind tag.
    const KIND: &'static str;
    /// The format version written (files of this or an older version load).
    const VERSION: u32;

    /// Checks that the parts of a loaded model fit together, so that using it cannot index
    /// out of range; the error says what is wrong.
    fn validate(&self) -> Result<(), String>;

    /// The model as versioned bytes.
    fn to_bytes(&self) -> Vec<u8> {
        encode(Self::KIND, Self::VERSION, self)
    }

    /// A model from [`Saved::to_bytes`] output, checked with [`Saved::validate`].
    fn from_bytes(bytes: &[u8]) -> Result<Self, LearnError> {
        let model: Self = decode(Self::KIND, Self::VERSION, bytes)?;
        model.validate().map_err(LearnError::Invalid)?;
        Ok(model)
    }
}

/// The second layout: checksum of the body only (read only).
const MAGIC_V1: &[u8; 6] = b"AUGMG\x01";
/// The first layout, without a checksum (read only).
const MAGIC_V0: &[u8; 6] = b"AUGMG\0";

/// Encodes `value` as a model of `kind` at format `version`.
#[allow(clippy::expect_used)] // postcard cannot fail on the in-memory models it is given
pub fn encode<T: Serialize>(kind: &str, version: u32, value: &T) -> Vec<u8> {
    let body = postcard::to_allocvec(value).expect("postcard encoding of an in-memory model");
    container::seal(kind, version, &body)
}

/// Decodes a model of `kind`; refuses other kinds, versions newer than `version` and files
/// whose checksum differs (a damaged file).
pub fn decode<T: DeserializeOwned>(
    kind: &str,
    version: u32,
    bytes: &[u8],
) -> Result<T, LearnError> {
    Ok(decode_prefix(kind, version, bytes)?.0)
}

/// As [`decode`], and the bytes of the body after the model (where a later format version
/// appends more).
pub fn decode_prefix<'a, T: DeserializeOwned>(
    kind: &str,
    version: u32,
    bytes: &'a [u8],
) -> Result<(T, &'a [u8]), LearnError> {
    decode_rest(kind, body(kind, version, bytes)?)
}

/// A value at the start of `rest` (bytes [`decode_prefix`] left) and what follows it.
pub fn decode_rest<'a, T: DeserializeOwned>(
    kind: &str,
    rest: &'a [u8],
) -> Result<(T, &'a [u8]), LearnError> {
    postcard::take_from_bytes(rest).map_err(|e| LearnError::Format(format!("{kind}: {e}")))
}

/// The checked body of a model file of `kind` in any layout.
fn body<'a>(kind: &str, version: u32, bytes: &'a [u8]) -> Result<&'a [u8], LearnError> {
    let bad = |m: String| LearnError::Format(m);
    if !container::is_container(bytes) {
        return decode_legacy(kind, version, bytes);
    }
    container::open(kind, version, bytes)
        .map_err(|r| match r {
            Refusal::NotContainer => bad("not an AugMG model (bad magic)".into()),
            Refusal::Truncated => bad("truncated header".into()),
            Refusal::Damaged => bad(format!("{kind}: the file is damaged (checksum mismatch)")),
            Refusal::WrongKind { found } => bad(format!("expected a {kind} model, found {found}")),
            Refusal::TooNew { version: v } => bad(format!(
                "{kind} format version {v} is newer than this build reads ({version})"
            )),
        })
        .map(|opened| opened.payload)
}

/// The body of a file in one of the two earlier layouts: magic, kind length, kind, version
/// (u32 LE), then (`AUGMG\x01` only) a CRC-32 of the body, then the body.
fn decode_legacy<'a>(kind: &str, version: u32, bytes: &'a [u8]) -> Result<&'a [u8], LearnError> {
    let bad = |m: String| LearnError::Format(m);
    let checked = bytes.starts_with(MAGIC_V1);
    if bytes.len() < MAGIC_V1.len() + 1 || !(checked || bytes.starts_with(MAGIC_V0)) {
        return Err(bad("not an AugMG model (bad magic)".into()));
    }
    let n = bytes[MAGIC_V1.len()] as usize;
    let kind_start = MAGIC_V1.len() + 1;
    let version_end = kind_start + n + 4;
    let body_start = version_end + if checked { 4 } else { 0 };
    if bytes.len() < body_start {
        return Err(bad("truncated header".into()));
    }
    let found = String::from_utf8_lossy(&bytes[kind_start..kind_start + n]);
    if found != kind {
        return Err(bad(format!("expected a {kind} model, found {found}")));
    }
    let v = container::le_u32_at(bytes, kind_start + n).unwrap_or_default();
    if v > version {
        return Err(bad(format!(
            "{kind} format version {v} is newer than this build reads ({version})"
        )));
    }
    let body = &bytes[body_start..];
    if checked {
        let stored = container::le_u32_at(bytes, version_end).unwrap_or_default();
        if crc32fast::hash(body) != stored {
            return Err(bad(format!(
                "{kind}: the file is damaged (checksum mismatch)"
            )));
        }
    }
    Ok(body)
}

/// Writes encoded model bytes to `path`.
pub fn save(path: &std::path::Path, bytes: &[u8]) -> Result<(), LearnError> {
    std::fs::write(path, bytes).map_err(|source| LearnError::Io {
        path: path.display().to_string(),
        source,
    })
}

/// Reads model bytes from `path`.
pub fn load(path: &std::path::Path) -> Result<Vec<u8>, LearnError> {
    crate::files::read(path, crate::files::MODEL).map_err(|source| LearnError::Io {
        path: path.display().to_string(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_old_container_and_damage() {
        let value: Vec<f64> = vec![1.5, -2.0, 3.25];
        let bytes = encode("demo", 3, &value);
        assert_eq!(decode::<Vec<f64>>("demo", 3, &bytes).unwrap(), value);
        let body = postcard::to_allocvec(&value).unwrap();
        // The first layout: no checksum.
        let mut old = MAGIC_V0.to_vec();
        old.push(4);
        old.extend_from_slice(b"demo");
        old.extend_from_slice(&3u32.to_le_bytes());
        old.extend_from_slice(&body);
        assert_eq!(decode::<Vec<f64>>("demo", 3, &old).unwrap(), value);
        // The second layout: a checksum of the body only.
        let mut v1 = MAGIC_V1.to_vec();
        v1.push(4);
        v1.extend_from_slice(b"demo");
        v1.extend_from_slice(&3u32.to_le_bytes());
        v1.extend_from_slice(&crc32fast::hash(&body).to_le_bytes());
        v1.extend_from_slice(&body);
        assert_eq!(decode::<Vec<f64>>("demo", 3, &v1).unwrap(), value);
        let mut damaged = v1.clone();
        *damaged.last_mut().unwrap() ^= 0x10;
        let err = decode::<Vec<f64>>("demo", 3, &damaged).unwrap_err();
        assert!(err.to_string().contains("damaged"), "{err}");
        // Any changed byte of the body is caught.
        for i in 19..bytes.len() {
            let mut damaged = bytes.clone();
            damaged[i] ^= 0x10;
            let err = decode::<Vec<f64>>("demo", 3, &damaged).unwrap_err();
            assert!(err.to_string().contains("damaged"), "{err}");
        }
        assert!(decode::<Vec<f64>>("other", 3, &bytes).is_err());
        assert!(decode::<Vec<f64>>("demo", 2, &bytes).is_err());
        assert!(decode::<Vec<f64>>("demo", 3, &bytes[..12]).is_err());
    }
}
