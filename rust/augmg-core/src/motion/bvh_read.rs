//! BVH reader. Own parser rather than `bvh_anim`: that crate panics on malformed
//! headers, rejects a header frame count that differs from the rows and cuts names at
//! spaces, and wrapping it safely would need a full validating pass of its own.
//!
//! Accepted: any per-joint rotation order, position channels on any joint, End Sites,
//! zero-length bones, several roots, CRLF or LF, tabs, a UTF-8 BOM. A header frame count
//! that differs from the rows is a warning (the rows win). Everything else that is
//! malformed is a `MotionError::Bvh` naming the file and the 1-based line.
// Readers of user files and the walk code: no unwrap, expect or panic (issue 18's audit).
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

use std::path::Path;

use glam::{DQuat, DVec3};

use super::channel::{rotation_from_channels, Channel};
use super::clip::Motion;
use super::error::MotionError;
use super::skeleton::{Joint, Skeleton};

/// Reads a BVH file.
pub fn read_bvh(path: &Path) -> Result<Motion, MotionError> {
    let bytes = crate::files::read(path, crate::files::BVH).map_err(|source| MotionError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut motion = parse_bvh(&bytes, &path.display().to_string())?;
    if let Some(stem) = path.file_stem() {
        motion.name = stem.to_string_lossy().into_owned();
    }
    Ok(motion)
}

/// Largest magnitude of any number in a BVH file (offsets, positions, angles): past it,
/// squared lengths and world positions overflow, and no real capture comes near it.
pub const MAX_VALUE: f64 = 1e9;

/// Parses BVH text; `file` names the source in error messages.
pub fn parse_bvh(bytes: &[u8], file: &str) -> Result<Motion, MotionError> {
    let text = decode(bytes, file)?;
    let lines = split_lines(text);
    let mut header = Header::new(&lines, file);
    let joints = header.hierarchy()?;
    let (declared, frame_time, data_start) = header.motion_section()?;
    let skeleton = Skeleton::new(joints).map_err(|e| MotionError::bvh(file, 1, e.to_string()))?;
    let (values, rows) = read_rows(&lines, data_start, &skeleton, file)?;
    let mut motion = build_motion(&skeleton, &values, rows, 1.0 / frame_time, file)?;
    if declared != rows {
        motion.warnings.push(format!(
            "{file}: header says {declared} frames but the file holds {rows} rows; using {rows}"
        ));
    }
    Ok(motion)
}

/// The lines of `text` ended by LF, CR LF or a lone CR (old Mac files), without their ends.
fn split_lines(text: &str) -> Vec<&str> {
    text.split('\n')
        .flat_map(|l| l.strip_suffix('\r').unwrap_or(l).split('\r'))
        .collect()
}

fn decode<'a>(bytes: &'a [u8], file: &str) -> Result<&'a str, MotionError> {
    let line_of = |pos: usize| {
        let before = &bytes[..pos];
        let lone_cr = before
            .windows(2)
            .filter(|w| w[0] == b'\r' && w[1] != b'\n')
            .count()
            + usize::from(before.last() == Some(&b'\r'));
        before.iter().filter(|&&b| b == b'\n').count() + lone_cr + 1
    };
    let text = std::str::from_utf8(bytes).map_err(|e| {
        MotionError::bvh(
            file,
            line_of(e.valid_up_to()),
            "not text (invalid UTF-8): binary data?",
        )
    })?;
    if let Some(pos) = text.bytes().position(|b| b == 0) {
        return Err(MotionError::bvh(
            file,
            line_of(pos),
            "NUL byte in the file: binary data?",
        ));
    }
    Ok(text.strip_prefix('\u{feff}').unwrap_or(text))
}

/// Token cursor over the header lines.
struct Header<'a> {
    lines: &'a [&'a str],
    file: &'a str,
    line: usize,
    tokens: Vec<&'a str>,
    next: usize,
}

impl<'a> Header<'a> {
    fn new(lines: &'a [&'a str], file: &'a str) -> Self {
        Header {
            lines,
            file,
            line: 0,
            tokens: Vec::new(),
            next: 0,
        }
    }

    fn err(&self, message: impl Into<String>) -> MotionError {
        MotionError::bvh(self.file, self.line.max(1), message)
    }

    /// The next token and the 1-based line it is on, or `None` at the end of the text.
    fn token(&mut self) -> Option<&'a str> {
        while self.next >= self.tokens.len() {
            if self.line >= self.lines.len() {
                return None;
            }
            self.tokens = self.lines[self.line].split_ascii_whitespace().collect();
            self.next = 0;
            self.line += 1;
        }
        self.next += 1;
        Some(self.tokens[self.next - 1])
    }

    /// The tokens left on the current line, consumed.
    fn rest_of_line(&mut self) -> &[&'a str] {
        let start = self.next.min(self.tokens.len());
        self.next = self.tokens.len();
        &self.tokens[start..]
    }

    fn expect_token(&mut self, what: &str) -> Result<&'a str, MotionError> {
        self.token()
            .ok_or_else(|| self.err(format!("file ends inside the header, expected {what}")))
    }

    fn expect(&mut self, keyword: &str) -> Result<(), MotionError> {
        let t = self.expect_token(&format!("'{keyword}'"))?;
        if t.eq_ignore_ascii_case(keyword) {
            Ok(())
        } else {
            Err(self.err(format!("expected '{keyword}', found '{}'", clip(t))))
        }
    }

    fn number(&mut self, what: &str) -> Result<f64, MotionError> {
        let t = self.expect_token(what)?;
        match t.parse::<f64>() {
            Ok(v) if v.abs() <= MAX_VALUE => Ok(v),
            Ok(v) if v.is_finite() => Err(self.err(format!(
                "{what}: {v:e} is beyond ±{MAX_VALUE:e} (no skeleton or motion is that large)"
            ))),
            _ => Err(self.err(format!("{what}: '{}' is not a finite number", clip(t)))),
        }
    }

    fn offset(&mut self) -> Result<DVec3, MotionError> {
        Ok(DVec3::new(
            self.number("OFFSET x")?,
            self.number("OFFSET y")?,
            self.number("OFFSET z")?,
        ))
    }

    /// HIERARCHY with one or more ROOT blocks, up to (and consuming) MOTION.
    fn hierarchy(&mut self) -> Result<Vec<Joint>, MotionError> {
        match self.token() {
            Some(t) if t.eq_ignore_ascii_case("HIERARCHY") => {}
            Some(t) => return Err(self.err(format!("expected 'HIERARCHY', found '{}'", clip(t)))),
            None => return Err(MotionError::bvh(self.file, 1, "empty file: no HIERARCHY")),
        }
        let mut joints = Vec::new();
        loop {
            match self.token() {
                Some(t) if t.eq_ignore_ascii_case("ROOT") => self.joint_tree(&mut joints)?,
                Some(t) if t.eq_ignore_ascii_case("MOTION") => break,
                Some(t) => {
                    return Err(
                        self.err(format!("expected 'ROOT' or 'MOTION', found '{}'", clip(t)))
                    )
                }
                None => return Err(self.err("file ends before the MOTION section")),
            }
        }
        if joints.is_empty() {
            return Err(self.err("the HIERARCHY has no ROOT joint"));
        }
        Ok(joints)
    }

    /// A ROOT block (its keyword consumed), iteratively so deep nesting cannot overflow.
    fn joint_tree(&mut self, joints: &mut Vec<Joint>) -> Result<(), MotionError> {
        let mut open: Vec<(usize, bool)> = Vec::new(); // (joint index, OFFSET seen)
        self.open_joint(joints, &mut open, None)?;
        while let Some(&(current, had_offset)) = open.last() {
            let t = self.token().ok_or_else(|| {
                self.err(format!(
                    "file ends inside the header: joint '{}' is not closed",
                    joints[current].name
                ))
            })?;
            match t.to_ascii_uppercase().as_str() {
                "OFFSET" => {
                    joints[current].offset = self.offset()?;
                    if let Some(top) = open.last_mut() {
                        top.1 = true;
                    }
                }
                "CHANNELS" => joints[current].channels = self.channels()?,
                "JOINT" => self.open_joint(joints, &mut open, Some(current))?,
                "END" => {
                    self.expect("Site")?;
                    self.expect("{")?;
                    self.expect("OFFSET")?;
                    let e = self.offset()?;
                    self.expect("}")?;
                    joints[current].end_sites.push(e);
                }
                "}" => {
                    open.pop();
                    if !had_offset {
                        return Err(
                            self.err(format!("joint '{}' has no OFFSET", joints[current].name))
                        );
                    }
                }
                _ => {
                    return Err(self.err(format!(
                        "unexpected '{}' in joint '{}'",
                        clip(t),
                        joints[current].name
                    )))
                }
            }
        }
        Ok(())
    }

    fn open_joint(
        &mut self,
        joints: &mut Vec<Joint>,
        open: &mut Vec<(usize, bool)>,
        parent: Option<usize>,
    ) -> Result<(), MotionError> {
        let mut words = self.rest_of_line().to_vec();
        let brace_on_line = words.last() == Some(&"{");
        if brace_on_line {
            words.pop();
        }
        if words.is_empty() {
            return Err(self.err("joint without a name"));
        }
        if !brace_on_line {
            self.expect("{")?;
        }
        joints.push(Joint {
            name: words.join(" "),
            parent,
            offset: DVec3::ZERO,
            channels: Vec::new(),
            end_sites: Vec::new(),
        });
        open.push((joints.len() - 1, false));
        Ok(())
    }

    /// `CHANNELS n name...` with the names on the same line.
    fn channels(&mut self) -> Result<Vec<Channel>, MotionError> {
        let words = self.rest_of_line().to_vec();
        let Some((count, names)) = words.split_first() else {
            return Err(self.err("CHANNELS without a count"));
        };
        let n: usize = count.parse().map_err(|_| {
            self.err(format!(
                "CHANNELS count '{}' is not a whole number",
                clip(count)
            ))
        })?;
        if names.len() != n {
            return Err(self.err(format!(
                "CHANNELS declares {n} channels but lists {}",
                names.len()
            )));
        }
        names
            .iter()
            .map(|name| {
                Channel::parse(name)
                    .ok_or_else(|| self.err(format!("unknown channel name '{}'", clip(name))))
            })
            .collect()
    }

    /// `Frames: n` and `Frame Time: t`; returns (declared frames, frame time, first data line index).
    fn motion_section(&mut self) -> Result<(usize, f64, usize), MotionError> {
        let next_line = |h: &mut Self, what: &str| -> Result<Vec<&'a str>, MotionError> {
            loop {
                if h.line >= h.lines.len() {
                    return Err(h.err(format!("file ends before '{what}'")));
                }
                let words: Vec<&str> = h.lines[h.line].split_ascii_whitespace().collect();
                h.line += 1;
                if !words.is_empty() {
                    return Ok(words);
                }
            }
        };
        let frames = next_line(self, "Frames:")?;
        if !frames[0].to_ascii_lowercase().starts_with("frames") {
            return Err(self.err(format!("expected 'Frames:', found '{}'", clip(frames[0]))));
        }
        let last = frames[frames.len() - 1].trim_start_matches(':');
        let declared: usize = last.trim_start_matches("Frames:").parse().map_err(|_| {
            self.err(format!(
                "frame count '{}' is not a whole number",
                clip(last)
            ))
        })?;
        let time = next_line(self, "Frame Time:")?;
        if !time[0].eq_ignore_ascii_case("Frame") {
            return Err(self.err(format!("expected 'Frame Time:', found '{}'", clip(time[0]))));
        }
        let t = time[time.len() - 1];
        let frame_time = match t.trim_start_matches("Time:").parse::<f64>() {
            Ok(v) if v.is_finite() && v > 0.0 => v,
            _ => return Err(self.err(format!("frame time '{}' is not a positive number", clip(t)))),
        };
        Ok((declared, frame_time, self.line))
    }
}

/// Reads the data rows: one frame per non-empty line, `channels` numbers each.
fn read_rows(
    lines: &[&str],
    start: usize,
    skeleton: &Skeleton,
    file: &str,
) -> Result<(Vec<f64>, usize), MotionError> {
    let width: usize = skeleton.joints().iter().map(|j| j.channels.len()).sum();
    let last_nonempty = lines
        .iter()
        .rposition(|l| !l.trim().is_empty())
        .unwrap_or(0);
    let mut values = Vec::with_capacity(width * lines.len().saturating_sub(start));
    let mut rows = 0;
    for (i, line) in lines.iter().enumerate().skip(start) {
        let before = values.len();
        for (col, word) in line.split_ascii_whitespace().enumerate() {
            match word.parse::<f64>() {
                Ok(v) if v.abs() <= MAX_VALUE => values.push(v),
                Ok(v) if v.is_finite() => {
                    return Err(MotionError::bvh(
                        file,
                        i + 1,
                        format!(
                            "frame {rows}, value {}: {v:e} is beyond ±{MAX_VALUE:e} (no motion \
                             is that large)",
                            col + 1
                        ),
                    ))
                }
                Ok(_) => {
                    return Err(MotionError::bvh(
                        file,
                        i + 1,
                        format!(
                            "frame {rows}, value {}: '{}' is not finite",
                            col + 1,
                            clip(word)
                        ),
                    ))
                }
                Err(_) => {
                    return Err(MotionError::bvh(
                        file,
                        i + 1,
                        format!(
                            "frame {rows}, value {}: '{}' is not a number",
                            col + 1,
                            clip(word)
                        ),
                    ))
                }
            }
        }
        let got = values.len() - before;
        if got == 0 {
            continue;
        }
        if got != width {
            let message = if i == last_nonempty && got < width {
                format!("file is cut inside frame {rows}: {got} of {width} values")
            } else {
                format!("frame {rows} has {got} values, the hierarchy needs {width}")
            };
            return Err(MotionError::bvh(file, i + 1, message));
        }
        rows += 1;
    }
    if rows == 0 {
        return Err(MotionError::bvh(
            file,
            start.max(1),
            "the MOTION section holds no frames",
        ));
    }
    Ok((values, rows))
}

fn build_motion(
    skeleton: &Skeleton,
    values: &[f64],
    rows: usize,
    fps: f64,
    file: &str,
) -> Result<Motion, MotionError> {
    let joints = skeleton.joints();
    let width = values.len() / rows;
    let rotation_axes: Vec<Vec<Channel>> = joints.iter().map(|j| j.rotation_channels()).collect();
    let mut translations = Vec::with_capacity(rows * joints.len());
    let mut rotations = Vec::with_capacity(rows * joints.len());
    let mut degrees = Vec::with_capacity(8);
    for row in values.chunks_exact(width) {
        let mut k = 0;
        for (joint, axes) in joints.iter().zip(&rotation_axes) {
            let mut t = joint.offset;
            degrees.clear();
            for c in &joint.channels {
                if c.is_rotation() {
                    degrees.push(row[k]);
                } else {
                    t[c.axis()] += row[k];
                }
                k += 1;
            }
            translations.push(t);
            rotations.push(if axes.is_empty() {
                DQuat::IDENTITY
            } else {
                rotation_from_channels(axes, &degrees)
            });
        }
    }
    Motion::new("", skeleton.clone(), fps, translations, rotations)
        .map_err(|e| MotionError::bvh(file, 1, e.to_string()))
}

/// A token shortened for an error message.
fn clip(s: &str) -> String {
    if s.chars().count() > 40 {
        format!("{}...", s.chars().take(40).collect::<String>())
    } else {
        s.to_string()
    }
}
