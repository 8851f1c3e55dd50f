//! What every decoder backend hands to the pipeline: native frames in decoder output order.

use std::path::{Path, PathBuf};

use super::error::VideoError;
use super::frames::SourceKind;

/// One decoded frame at native size, packed rows of `width * channels` bytes.
#[derive(Clone, Debug)]
pub(crate) struct RawFrame {
    /// Presentation time in seconds (container timestamps), if the decoder gave one.
    pub time: Option<f64>,
    pub width: u32,
    pub height: u32,
    pub data: Vec<u8>,
}

/// What a backend knows about its stream before decoding.
#[derive(Clone, Debug)]
pub(crate) struct StreamInfo {
    pub kind: SourceKind,
    pub codec: String,
    pub width: u32,
    pub height: u32,
    /// Nominal frame rate; 0 when the container gives none.
    pub fps: f64,
    pub backend: &'static str,
}

/// A backend: yields native frames (gray or RGB) in decoder output order.
pub(crate) trait FrameReader {
    /// Stream facts known after opening.
    fn info(&self) -> &StreamInfo;
    /// Asks for frames scaled to `size` (area filter) before the first frame; a backend
    /// that cannot scale keeps the native size and the pipeline resizes.
    fn scale_to(&mut self, _size: (u32, u32)) {}
    /// The next frame, `None` at the end of the stream.
    fn next_frame(&mut self) -> Result<Option<RawFrame>, VideoError>;
    /// Called after the last frame (`decoded` frames in all): reports truncation or a
    /// failed decoder process.
    fn finish(&mut self, decoded: usize) -> Result<(), VideoError>;
}

/// The frame count a container declares, counted (MP4's `nb_frames`) or estimated from a
/// duration (Matroska and other containers without a count).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Declared {
    /// Frames; 0 when the container says nothing.
    pub frames: usize,
    /// Whether `frames` comes from a duration times the rate.
    pub estimated: bool,
}

impl Declared {
    /// The count from a duration of `seconds` at `fps` (none when either is unusable).
    pub fn from_duration(seconds: Option<f64>, fps: f64) -> Declared {
        match seconds {
            Some(s) if s.is_finite() && s > 0.0 && fps > 0.0 && s * fps < 1e9 => Declared {
                frames: (s * fps).round() as usize,
                estimated: true,
            },
            _ => Declared::default(),
        }
    }

    /// `Truncated` when `decoded` frames fall short of the `frames - discarded` expected:
    /// an estimate, which can round either way and count the last frame's display time,
    /// has a slack of 2% (at least 2 frames).
    pub fn check(&self, path: &Path, decoded: usize, discarded: usize) -> Result<(), VideoError> {
        let expected = self.frames.saturating_sub(discarded);
        let slack = if self.estimated {
            (expected / 50).max(2)
        } else {
            0
        };
        if self.frames > 0 && decoded + slack < expected {
            return Err(VideoError::Truncated {
                file: path.to_path_buf(),
                frame: decoded,
                expected,
            });
        }
        Ok(())
    }
}

/// Seconds in a Matroska-style `DURATION` tag (`HH:MM:SS.fraction`).
pub(crate) fn tag_seconds(tag: &str) -> Option<f64> {
    let mut parts = tag.trim().split(':');
    let (h, m, s) = (parts.next()?, parts.next()?, parts.next()?);
    if parts.next().is_some() {
        return None;
    }
    let seconds =
        h.parse::<f64>().ok()? * 3600.0 + m.parse::<f64>().ok()? * 60.0 + s.parse::<f64>().ok()?;
    (seconds.is_finite() && seconds > 0.0).then_some(seconds)
}

/// How a path is read.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) enum Input {
    /// A container file for FFmpeg.
    Container(PathBuf),
    /// Image files in display order.
    Images(Vec<PathBuf>),
}

const IMAGE_EXTENSIONS: [&str; 3] = ["png", "jpg", "jpeg"];

fn is_image(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .map(|e| IMAGE_EXTENSIONS.contains(&e.to_ascii_lowercase().as_str()))
        .unwrap_or(false)
}

/// Splits a printf pattern `prefix%0Nd suffix` into (prefix, width, suffix); `%%` is a literal.
fn parse_pattern(s: &str) -> Option<(String, usize, String)> {
    let bytes = s.as_bytes();
    let mut prefix = String::new();
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            if bytes.get(i + 1) == Some(&b'%') {
                prefix.push('%');
                i += 2;
                continue;
            }
            let mut j = i + 1;
            while j < bytes.len() && bytes[j].is_ascii_digit() {
                j += 1;
            }
            if bytes.get(j) == Some(&b'd') {
                let width = s[i + 1..j].parse::<usize>().unwrap_or(0);
                let suffix = s[j + 1..].replace("%%", "%");
                if suffix.contains('%') {
                    return None;
                }
                return Some((prefix, width, suffix));
            }
            return None;
        }
        let ch = s[i..].chars().next()?;
        prefix.push(ch);
        i += ch.len_utf8();
    }
    None
}

/// Natural order: digit runs compare as numbers, so `f2.png` < `f10.png`.
fn natural_key(name: &str) -> Vec<(u8, u128, String)> {
    let mut key = Vec::new();
    let mut chars = name.chars().peekable();
    while let Some(&c) = chars.peek() {
        let digit = c.is_ascii_digit();
        let mut run = String::new();
        while let Some(&d) = chars.peek() {
            if d.is_ascii_digit() != digit {
                break;
            }
            run.push(d);
            chars.next();
        }
        if digit {
            let v = run.parse::<u128>().unwrap_or(u128::MAX);
            key.push((0, v, run));
        } else {
            key.push((1, 0, run));
        }
    }
    key
}

/// Decides how to read `path`: a directory of images, a printf pattern, one image, or a
/// container.
pub(crate) fn classify(path: &Path) -> Result<Input, VideoError> {
    if path.is_dir() {
        let entries = std::fs::read_dir(path).map_err(|e| VideoError::open(path, e.to_string()))?;
        let mut files: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.is_file() && is_image(p))
            .collect();
        if files.is_empty() {
            return Err(VideoError::open(
                path,
                "directory holds no PNG or JPEG images",
            ));
        }
        files.sort_by_cached_key(|p| {
            natural_key(&p.file_name().unwrap_or_default().to_string_lossy())
        });
        return Ok(Input::Images(files));
    }
    if path.exists() {
        if is_image(path) {
            return Ok(Input::Images(vec![path.to_path_buf()]));
        }
        return Ok(Input::Container(path.to_path_buf()));
    }
    let text = path.to_string_lossy();
    if let Some((prefix, width, suffix)) = parse_pattern(&text) {
        let name = |n: usize| PathBuf::from(format!("{prefix}{n:0width$}{suffix}"));
        // Like FFmpeg's image2: the first index may be any of 0..=4.
        let Some(start) = (0..=4).find(|&n| name(n).is_file()) else {
            return Err(VideoError::open(
                path,
                format!(
                    "no file matches the pattern (tried {} .. {})",
                    name(0).display(),
                    name(4).display()
                ),
            ));
        };
        let files: Vec<PathBuf> = (start..).map(name).take_while(|p| p.is_file()).collect();
        return Ok(Input::Images(files));
    }
    Err(VideoError::open(path, "no such file or directory"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn patterns() {
        assert_eq!(
            parse_pattern("/a/f_%04d.png"),
            Some(("/a/f_".into(), 4, ".png".into()))
        );
        assert_eq!(
            parse_pattern("x%d.jpg"),
            Some(("x".into(), 0, ".jpg".into()))
        );
        assert_eq!(
            parse_pattern("100%%_%03d.png"),
            Some(("100%_".into(), 3, ".png".into()))
        );
        assert_eq!(parse_pattern("plain.png"), None);
        assert_eq!(parse_pattern("a%s.png"), None);
    }

    #[test]
    fn natural_order() {
        let mut v = vec!["f10.png", "f2.png", "f1.png", "g.png"];
        v.sort_by_cached_key(|s| natural_key(s));
        assert_eq!(v, vec!["f1.png", "f2.png", "f10.png", "g.png"]);
    }
}
