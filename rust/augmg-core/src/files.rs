//! Reading files a user names: regular files only, within a size ceiling per format, so
//! `/dev/zero`, a FIFO or a runaway file is refused before anything is allocated.
// Readers of user files and the walk code: no unwrap, expect or panic (issue 18's audit).
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

use std::io::{self, Read};
use std::path::Path;

/// A size ceiling no real file of a format reaches.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Ceiling {
    /// What the file holds, for the error ("BVH file").
    pub what: &'static str,
    /// Largest size accepted, in bytes.
    pub bytes: u64,
}

impl Ceiling {
    const fn mib(what: &'static str, mib: u64) -> Ceiling {
        Ceiling {
            what,
            bytes: mib << 20,
        }
    }
}

/// BVH motion capture (the largest shared file is 3 MB; a day of 120 fps capture ~1 GB).
pub const BVH: Ceiling = Ceiling::mib("BVH file", 2048);
/// DeepMimic motion JSON and its humanoid URDF.
pub const DEEPMIMIC: Ceiling = Ceiling::mib("DeepMimic file", 512);
/// Saved models (recognisers, vocabularies, SVMs).
pub const MODEL: Ceiling = Ceiling::mib("model file", 2048);
/// Saved motion graphs.
pub const GRAPH: Ceiling = Ceiling::mib("motion graph file", 4096);
/// Behaviour model JSON.
pub const BEHAVIOUR: Ceiling = Ceiling::mib("behaviour file", 256);
/// 2D keypoint JSON (OpenPose / COCO style).
pub const KEYPOINTS: Ceiling = Ceiling::mib("keypoints file", 1024);
/// PNG pictures.
pub const PNG: Ceiling = Ceiling::mib("PNG file", 512);

/// The bytes of `path` if it is a regular file within `ceiling`; otherwise an
/// `InvalidInput` error saying why (the caller adds the path).
pub fn read(path: &Path, ceiling: Ceiling) -> io::Result<Vec<u8>> {
    let meta = std::fs::metadata(path)?;
    if meta.is_dir() {
        return Err(io::Error::new(
            io::ErrorKind::IsADirectory,
            format!("is a directory, not a {}", ceiling.what),
        ));
    }
    if !meta.is_file() {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!(
                "is not a regular file (a device, pipe or socket), not a {}",
                ceiling.what
            ),
        ));
    }
    let too_big = |size: u64| {
        io::Error::new(
            io::ErrorKind::InvalidInput,
            format!(
                "is {size} bytes; a {} is at most {} bytes",
                ceiling.what, ceiling.bytes
            ),
        )
    };
    if meta.len() > ceiling.bytes {
        return Err(too_big(meta.len()));
    }
    let mut bytes = Vec::new();
    bytes
        .try_reserve_exact(meta.len() as usize)
        .map_err(|e| io::Error::new(io::ErrorKind::OutOfMemory, e.to_string()))?;
    // A file that grows while it is read stops at the ceiling too.
    std::fs::File::open(path)?
        .take(ceiling.bytes + 1)
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > ceiling.bytes {
        return Err(too_big(bytes.len() as u64));
    }
    Ok(bytes)
}

/// [`read`] as UTF-8 text (a leading byte-order mark is dropped).
pub fn read_text(path: &Path, ceiling: Ceiling) -> io::Result<String> {
    let bytes = read(path, ceiling)?;
    let body = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(&bytes);
    String::from_utf8(body.to_vec()).map_err(|e| {
        io::Error::new(
            io::ErrorKind::InvalidData,
            format!("is not UTF-8 text (byte {})", e.utf8_error().valid_up_to()),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const TINY: Ceiling = Ceiling {
        what: "test file",
        bytes: 8,
    };

    #[test]
    fn regular_files_within_the_ceiling_are_read() {
        let dir = std::env::temp_dir().join(format!("augmg-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let ok = dir.join("ok");
        std::fs::write(&ok, b"\xEF\xBB\xBFabc").unwrap();
        assert_eq!(read(&ok, TINY).unwrap(), b"\xEF\xBB\xBFabc");
        assert_eq!(read_text(&ok, TINY).unwrap(), "abc");
        let big = dir.join("big");
        std::fs::write(&big, [0u8; 9]).unwrap();
        let e = read(&big, TINY).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
        assert!(
            e.to_string().contains("9 bytes; a test file is at most 8"),
            "{e}"
        );
        let e = read(&dir, TINY).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::IsADirectory);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn devices_are_refused_without_reading() {
        for dev in ["/dev/zero", "/dev/urandom"] {
            let e = read(Path::new(dev), BVH).unwrap_err();
            assert_eq!(e.kind(), io::ErrorKind::InvalidInput, "{dev}");
            assert!(e.to_string().contains("not a regular file"), "{e}");
        }
    }
}
