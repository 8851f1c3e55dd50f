//! The one file container every saved model and graph uses: a magic tag, the content's kind, a
//! format version, a CRC-32 and the payload. The checksum covers the kind, the version and the
//! payload, so any changed byte after the magic is reported as damage.
//!
//! Layout: `AUGMG\x02`, kind length (1 byte), kind (UTF-8), version (u32 LE), CRC-32 (u32 LE)
//! of kind + version + payload, payload. Older layouts are read by their owners
//! (`learn::persist`, `MotionGraph::load`).
// Readers of user files and the walk code: no unwrap, expect or panic (issue 18's audit).
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

/// Magic tag of the container.
pub const MAGIC: &[u8; 6] = b"AUGMG\x02";

/// Why a container was refused; its owner words the message for its kind of file.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Refusal {
    /// The bytes do not start with [`MAGIC`].
    #[error("not an AugMG file")]
    NotContainer,
    /// The header is cut short.
    #[error("truncated header")]
    Truncated,
    /// The checksum differs: some byte after the magic changed.
    #[error("the file is damaged (checksum mismatch)")]
    Damaged,
    /// The container holds another kind of content.
    #[error("holds a {found}")]
    WrongKind { found: String },
    /// The format version is newer than the reader knows.
    #[error("format version {version} is newer than this build reads")]
    TooNew { version: u32 },
}

/// An opened container: its version and payload.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sealed<'a> {
    /// Format version of the payload.
    pub version: u32,
    /// The payload bytes.
    pub payload: &'a [u8],
}

fn checksum(kind: &[u8], version: [u8; 4], payload: &[u8]) -> u32 {
    let mut h = crc32fast::Hasher::new();
    h.update(kind);
    h.update(&version);
    h.update(payload);
    h.finalize()
}

/// The little-endian `u32` at byte `at`, if `bytes` hold it whole.
pub(crate) fn le_u32_at(bytes: &[u8], at: usize) -> Option<u32> {
    let b: [u8; 4] = bytes.get(at..at.checked_add(4)?)?.try_into().ok()?;
    Some(u32::from_le_bytes(b))
}

/// Whether `bytes` start like a container.
pub fn is_container(bytes: &[u8]) -> bool {
    bytes.starts_with(MAGIC)
}

/// `payload` sealed as content of `kind` (at most 255 bytes) at format `version`.
pub fn seal(kind: &str, version: u32, payload: &[u8]) -> Vec<u8> {
    assert!(
        kind.len() <= 255,
        "container kind {kind:?} is longer than 255 bytes"
    );
    let v = version.to_le_bytes();
    let mut out = Vec::with_capacity(MAGIC.len() + 9 + kind.len() + payload.len());
    out.extend_from_slice(MAGIC);
    out.push(kind.len() as u8);
    out.extend_from_slice(kind.as_bytes());
    out.extend_from_slice(&v);
    out.extend_from_slice(&checksum(kind.as_bytes(), v, payload).to_le_bytes());
    out.extend_from_slice(payload);
    out
}

/// Opens a container of `kind`: checks the checksum first (damage), then the kind and that
/// the version is at most `max_version`.
pub fn open<'a>(kind: &str, max_version: u32, bytes: &'a [u8]) -> Result<Sealed<'a>, Refusal> {
    let (true, Some(&n)) = (is_container(bytes), bytes.get(MAGIC.len())) else {
        return Err(Refusal::NotContainer);
    };
    let n = usize::from(n);
    let kind_start = MAGIC.len() + 1;
    let version_at = kind_start + n;
    let payload_start = version_at + 8;
    let (Some(found), Some(version), Some(stored), Some(payload)) = (
        bytes.get(kind_start..version_at),
        le_u32_at(bytes, version_at),
        le_u32_at(bytes, version_at + 4),
        bytes.get(payload_start..),
    ) else {
        return Err(Refusal::Truncated);
    };
    if checksum(found, version.to_le_bytes(), payload) != stored {
        return Err(Refusal::Damaged);
    }
    if found != kind.as_bytes() {
        return Err(Refusal::WrongKind {
            found: String::from_utf8_lossy(found).into_owned(),
        });
    }
    if version > max_version {
        return Err(Refusal::TooNew { version });
    }
    Ok(Sealed { version, payload })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_damage_kind_and_version() {
        let bytes = seal("demo", 3, b"payload");
        assert_eq!(
            open("demo", 3, &bytes).unwrap(),
            Sealed {
                version: 3,
                payload: b"payload"
            }
        );
        for i in MAGIC.len() + 1..bytes.len() {
            let mut damaged = bytes.clone();
            damaged[i] ^= 0x10;
            assert_eq!(open("demo", 3, &damaged), Err(Refusal::Damaged), "byte {i}");
        }
        let found = "demo".to_string();
        assert_eq!(open("other", 3, &bytes), Err(Refusal::WrongKind { found }));
        assert_eq!(open("demo", 2, &bytes), Err(Refusal::TooNew { version: 3 }));
        assert_eq!(open("demo", 3, &bytes[..10]), Err(Refusal::Truncated));
        assert_eq!(open("demo", 3, b"AUGMG\x01"), Err(Refusal::NotContainer));
    }
}
