//! Versioned binary model files: a magic tag, the model kind, a format version, then the model
//! in `postcard` (compact serde) encoding.

use super::LearnError;
use serde::{de::DeserializeOwned, Serialize};

const MAGIC: &[u8; 6] = b"AUGMG\0";

/// Encodes `value` as a model of `kind` at format `version`.
pub fn encode<T: Serialize>(kind: &str, version: u32, value: &T) -> Vec<u8> {
    let mut out = Vec::with_capacity(64);
    out.extend_from_slice(MAGIC);
    out.push(kind.len() as u8);
    out.extend_from_slice(kind.as_bytes());
    out.extend_from_slice(&version.to_le_bytes());
    let body = postcard::to_allocvec(value).expect("postcard encoding of an in-memory model");
    out.extend_from_slice(&body);
    out
}

/// Decodes a model of `kind`; refuses other kinds and versions newer than `version`.
pub fn decode<T: DeserializeOwned>(
    kind: &str,
    version: u32,
    bytes: &[u8],
) -> Result<T, LearnError> {
    let bad = |m: String| LearnError::Format(m);
    if bytes.len() < MAGIC.len() + 1 || &bytes[..MAGIC.len()] != MAGIC {
        return Err(bad("not an AugMG model (bad magic)".into()));
    }
    let n = bytes[MAGIC.len()] as usize;
    let kind_start = MAGIC.len() + 1;
    let body_start = kind_start + n + 4;
    if bytes.len() < body_start {
        return Err(bad("truncated header".into()));
    }
    let found = String::from_utf8_lossy(&bytes[kind_start..kind_start + n]);
    if found != kind {
        return Err(bad(format!("expected a {kind} model, found {found}")));
    }
    let v = u32::from_le_bytes(bytes[kind_start + n..body_start].try_into().unwrap());
    if v > version {
        return Err(bad(format!(
            "{kind} format version {v} is newer than this build reads ({version})"
        )));
    }
    postcard::from_bytes(&bytes[body_start..]).map_err(|e| bad(format!("{kind}: {e}")))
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
    std::fs::read(path).map_err(|source| LearnError::Io {
        path: path.display().to_string(),
        source,
    })
}
