//! Keypoint files: OpenPose BODY_25 / COCO-18, COCO-17 and MediaPipe-33 JSON.
//!
//! Accepted layouts (the format is detected, or forced by the caller):
//! - **OpenPose**: one file per frame, `{"people": [{"pose_keypoints_2d": [x, y, c, ...]}]}`
//!   with 25 (BODY_25) or 18 (COCO-18) points; the person with the highest summed confidence is
//!   kept; a frame with nobody yields keypoints with every score 0. A point OpenPose did not
//!   find (c = 0) is missing.
//! - **COCO-17**: a COCO keypoint annotation file (`annotations[].keypoints`, 51 numbers), one
//!   result per annotation, in file order; `frame` is the position of its `image_id` in
//!   `images` and the image size comes from there. Visibility flags map to scores
//!   0 (not labelled: missing), 1 (labelled, hidden: 0.5), 2 (visible: 1.0). Also a bare
//!   17 x 3 list (or a list of them, or flat lists of 51) whose third number is a confidence.
//! - **MediaPipe-33**: a list of 33 objects `{"x", "y", "z"?, "visibility"?, "presence"?}`, a
//!   list of such lists (frames), or `{"landmarks": [...]}` / `{"frames": [{"landmarks":
//!   [...]}, ...]}`. Coordinates are normalised to the image (MediaPipe's `pose_landmarks`)
//!   when the file says `"normalized": true`, or, when it says nothing, when every x and y lies
//!   in [-1, 2]; normalised coordinates become pixels when the image size is known (the file's
//!   `image_width`/`image_height`, or the caller's), else they stay normalised. Visibility is a
//!   probability as MediaPipe writes it (absent: 1); z is scaled like x.
//! - A bare list of N x 3 numbers (or flat 3N) with N = 25, 18 or 33 is read as BODY_25,
//!   COCO-18 or MediaPipe-33 (x, y, score) in pixels.
//!
//! A directory reads every `*.json` file in it in natural order (`frame_2` before `frame_10`).
// Readers of user files and the walk code: no unwrap, expect or panic (issue 18's audit).
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

use std::path::{Path, PathBuf};

use serde_json::Value;

use super::error::PoseError;
use super::keypoints::{KeypointFormat, Keypoints};

/// Reads keypoints from a file or a directory of JSON files (see the module notes).
///
/// `format` forces a layout; `image_size` (width, height) scales normalised coordinates.
pub fn read_keypoints(
    path: &Path,
    format: Option<KeypointFormat>,
    image_size: Option<(u32, u32)>,
) -> Result<Vec<Keypoints>, PoseError> {
    let io = |source| PoseError::Io {
        path: path.to_path_buf(),
        source,
    };
    if path.is_dir() {
        let mut files: Vec<PathBuf> = std::fs::read_dir(path)
            .map_err(io)?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| {
                p.is_file()
                    && p.extension()
                        .is_some_and(|e| e.eq_ignore_ascii_case("json"))
            })
            .collect();
        files.sort_by_key(|p| natural_key(&p.file_name().unwrap_or_default().to_string_lossy()));
        if files.is_empty() {
            return Err(PoseError::format(path, "no .json files in this directory"));
        }
        let mut out = Vec::new();
        for (i, f) in files.iter().enumerate() {
            let one = read_file(f, format, image_size)?;
            let single = one.len() == 1;
            for mut kp in one {
                if single && kp.frame.is_none() {
                    kp.frame = Some(i);
                }
                out.push(kp);
            }
        }
        return Ok(renumber(out));
    }
    Ok(renumber(read_file(path, format, image_size)?))
}

/// Frames default to their position in the list.
fn renumber(mut v: Vec<Keypoints>) -> Vec<Keypoints> {
    for (i, kp) in v.iter_mut().enumerate() {
        if kp.frame.is_none() {
            kp.frame = Some(i);
        }
    }
    v
}

fn read_file(
    path: &Path,
    format: Option<KeypointFormat>,
    image_size: Option<(u32, u32)>,
) -> Result<Vec<Keypoints>, PoseError> {
    let text =
        crate::files::read_text(path, crate::files::KEYPOINTS).map_err(|source| PoseError::Io {
            path: path.to_path_buf(),
            source,
        })?;
    parse_keypoints(&text, format, image_size).map_err(|m| PoseError::format(path, m))
}

/// Parses keypoint JSON text (see the module notes); errors are plain messages.
pub fn parse_keypoints(
    text: &str,
    format: Option<KeypointFormat>,
    image_size: Option<(u32, u32)>,
) -> Result<Vec<Keypoints>, String> {
    let v: Value = serde_json::from_str(text).map_err(|e| format!("not JSON: {e}"))?;
    if let Value::Object(o) = &v {
        let size = image_size.or_else(|| object_size(&v));
        if o.contains_key("people") {
            return Ok(vec![openpose_frame(&v, format)?]);
        }
        if let Some(ann) = o.get("annotations") {
            return coco_annotations(&v, ann, size);
        }
        if let Some(frames) = o.get("frames").and_then(Value::as_array) {
            let normalized = o.get("normalized").and_then(Value::as_bool);
            let mut out = Vec::new();
            for f in frames {
                let fsize = object_size(f).or(size);
                let lm = f.get("landmarks").unwrap_or(f);
                let flag = f.get("normalized").and_then(Value::as_bool).or(normalized);
                out.push(generic_frame(lm, format, fsize, flag)?);
            }
            return Ok(out);
        }
        if let Some(lm) = o.get("landmarks") {
            let normalized = o.get("normalized").and_then(Value::as_bool);
            return Ok(vec![generic_frame(lm, format, size, normalized)?]);
        }
        if let Some(kp) = o.get("keypoints") {
            return Ok(vec![generic_frame(kp, format, size, None)?]);
        }
        return Err(
            "unknown keypoint JSON: expected OpenPose 'people', COCO 'annotations', \
             MediaPipe 'landmarks'/'frames', or a list"
                .into(),
        );
    }
    let arr = v
        .as_array()
        .ok_or("keypoint JSON must be an object or a list")?;
    if arr.is_empty() {
        return Ok(Vec::new());
    }
    // One frame (a list of points or a flat list) or many (a list of those).
    let is_frame = |x: &Value| -> bool {
        match x {
            Value::Number(_) => true,
            Value::Object(o) => o.contains_key("x"),
            Value::Array(a) => a.first().is_some_and(Value::is_number) && a.len() <= 4,
            _ => false,
        }
    };
    if arr.iter().all(is_frame) {
        return Ok(vec![generic_frame(&v, format, image_size, None)?]);
    }
    arr.iter()
        .map(|f| {
            let lm = f.get("landmarks").unwrap_or(f);
            generic_frame(lm, format, image_size.or_else(|| object_size(f)), None)
        })
        .collect()
}

fn object_size(v: &Value) -> Option<(u32, u32)> {
    let w = v.get("image_width").or_else(|| v.get("width"))?.as_f64()?;
    let h = v
        .get("image_height")
        .or_else(|| v.get("height"))?
        .as_f64()?;
    (w > 0.0 && h > 0.0).then_some((w as u32, h as u32))
}

fn numbers(v: &Value) -> Result<Vec<f64>, String> {
    v.as_array()
        .ok_or("expected a list of numbers")?
        .iter()
        .map(|x| match x {
            Value::Number(n) => n.as_f64().ok_or_else(|| "bad number".to_string()),
            Value::Null => Ok(f64::NAN),
            _ => Err(format!("expected a number, got {x}")),
        })
        .collect()
}

fn layout_for(n: usize, forced: Option<KeypointFormat>) -> Result<KeypointFormat, String> {
    if let Some(f) = forced {
        let want = f.names().len();
        if want != 0 && want != n {
            return Err(format!("{} has {want} points, the data has {n}", f.name()));
        }
        return Ok(f);
    }
    Ok(match n {
        25 => KeypointFormat::OpenPose25,
        18 => KeypointFormat::OpenPose18,
        17 => KeypointFormat::Coco17,
        33 => KeypointFormat::MediaPipe33,
        15 => KeypointFormat::Body,
        _ => {
            return Err(format!(
                "{n} points match no known layout (25 BODY_25, 18 COCO-18, 17 COCO-17, \
                 33 MediaPipe, 15 body model)"
            ))
        }
    })
}

/// Points from (x, y, score) triples; a score <= 0 or a NaN coordinate marks a missing point.
fn from_triples(triples: &[f64], layout: KeypointFormat) -> Keypoints {
    let n = triples.len() / 3;
    let names = layout.names().iter().map(|s| s.to_string()).collect();
    let mut xy = Vec::with_capacity(n);
    let mut scores = Vec::with_capacity(n);
    for t in triples.chunks_exact(3) {
        let present = t[2] > 0.0 && t[0].is_finite() && t[1].is_finite();
        xy.push(if present { [t[0], t[1]] } else { [f64::NAN; 2] });
        scores.push(if present { t[2].min(1.0) } else { 0.0 });
    }
    Keypoints::new(names, xy, scores, layout)
}

fn openpose_frame(v: &Value, forced: Option<KeypointFormat>) -> Result<Keypoints, String> {
    let people = v
        .get("people")
        .and_then(Value::as_array)
        .ok_or("'people' must be a list")?;
    let mut best: Option<(f64, Vec<f64>)> = None;
    for p in people {
        let k = p
            .get("pose_keypoints_2d")
            .ok_or("a person without 'pose_keypoints_2d'")?;
        let t = numbers(k)?;
        if !t.len().is_multiple_of(3) {
            return Err(format!(
                "pose_keypoints_2d has {} numbers, not x y c triples",
                t.len()
            ));
        }
        let total: f64 = t.chunks_exact(3).map(|c| c[2].max(0.0)).sum();
        if best.as_ref().is_none_or(|(s, _)| total > *s) {
            best = Some((total, t));
        }
    }
    match best {
        Some((_, t)) => {
            let layout = layout_for(t.len() / 3, forced)?;
            if !matches!(
                layout,
                KeypointFormat::OpenPose25 | KeypointFormat::OpenPose18
            ) {
                return Err(format!(
                    "OpenPose file with {} points (want 25 or 18)",
                    t.len() / 3
                ));
            }
            Ok(from_triples(&t, layout))
        }
        None => {
            let layout = forced.unwrap_or(KeypointFormat::OpenPose25);
            let n = layout.names().len();
            Ok(from_triples(&vec![0.0; 3 * n], layout))
        }
    }
}

fn coco_annotations(
    root: &Value,
    ann: &Value,
    size: Option<(u32, u32)>,
) -> Result<Vec<Keypoints>, String> {
    let ann = ann.as_array().ok_or("'annotations' must be a list")?;
    let images: Vec<&Value> = root
        .get("images")
        .and_then(Value::as_array)
        .map(|a| a.iter().collect())
        .unwrap_or_default();
    let mut out = Vec::new();
    for a in ann {
        let Some(k) = a.get("keypoints") else {
            continue;
        };
        let t = numbers(k)?;
        if t.len() != 51 {
            return Err(format!(
                "a COCO annotation has {} keypoint numbers (want 51)",
                t.len()
            ));
        }
        let flags: Vec<f64> = t
            .chunks_exact(3)
            .flat_map(|c| {
                let s = match c[2] as i64 {
                    2 => 1.0,
                    1 => 0.5,
                    _ => 0.0,
                };
                [c[0], c[1], s]
            })
            .collect();
        let mut kp = from_triples(&flags, KeypointFormat::Coco17);
        let id = a.get("image_id");
        let pos = id.and_then(|id| images.iter().position(|im| im.get("id") == Some(id)));
        kp.frame = pos;
        kp.image_size = pos.and_then(|p| object_size(images[p])).or(size);
        out.push(kp);
    }
    Ok(out)
}

/// One frame from a list of landmark objects, point triples or a flat list.
fn generic_frame(
    v: &Value,
    forced: Option<KeypointFormat>,
    size: Option<(u32, u32)>,
    normalized: Option<bool>,
) -> Result<Keypoints, String> {
    let arr = v.as_array().ok_or("a frame must be a list of points")?;
    if arr.first().is_some_and(Value::is_object) {
        return landmark_objects(arr, forced, size, normalized);
    }
    let flat: Vec<f64> = if arr.first().is_some_and(Value::is_array) {
        let mut f = Vec::new();
        for p in arr {
            let t = numbers(p)?;
            if t.len() < 3 {
                return Err(format!(
                    "a point needs x, y, score, got {} numbers",
                    t.len()
                ));
            }
            f.extend_from_slice(&t[..3]);
        }
        f
    } else {
        numbers(v)?
    };
    if !flat.len().is_multiple_of(3) {
        return Err(format!("{} numbers are not x y score triples", flat.len()));
    }
    let layout = layout_for(flat.len() / 3, forced)?;
    let mut kp = from_triples(&flat, layout);
    kp.image_size = size;
    Ok(kp)
}

fn landmark_objects(
    arr: &[Value],
    forced: Option<KeypointFormat>,
    size: Option<(u32, u32)>,
    normalized: Option<bool>,
) -> Result<Keypoints, String> {
    let layout = layout_for(arr.len(), forced.or(Some(KeypointFormat::MediaPipe33)))?;
    let field = |p: &Value, k: &str| p.get(k).and_then(Value::as_f64);
    let mut xy = Vec::new();
    let mut z = Vec::new();
    let mut scores = Vec::new();
    let mut presence = Vec::new();
    for p in arr {
        let x = field(p, "x").ok_or("a landmark without x")?;
        let y = field(p, "y").ok_or("a landmark without y")?;
        xy.push([x, y]);
        z.push(field(p, "z").unwrap_or(0.0));
        scores.push(field(p, "visibility").unwrap_or(1.0).clamp(0.0, 1.0));
        presence.push(field(p, "presence").unwrap_or(1.0).clamp(0.0, 1.0));
    }
    let normalized = normalized.unwrap_or_else(|| {
        xy.iter()
            .all(|p| (-1.0..=2.0).contains(&p[0]) && (-1.0..=2.0).contains(&p[1]))
    });
    if let (true, Some((w, h))) = (normalized, size) {
        for (p, d) in xy.iter_mut().zip(z.iter_mut()) {
            p[0] *= w as f64;
            p[1] *= h as f64;
            *d *= w as f64;
        }
    }
    let names = layout.names().iter().map(|s| s.to_string()).collect();
    let mut kp = Keypoints::new(names, xy, scores, layout);
    kp.image_size = size;
    kp.z = Some(z);
    kp.presence = Some(presence);
    Ok(kp)
}

/// Sort key that orders embedded numbers by value (`f2` before `f10`).
fn natural_key(s: &str) -> Vec<(u8, u64, String)> {
    let mut out = Vec::new();
    let mut digits = String::new();
    let mut text = String::new();
    for c in s.chars() {
        if c.is_ascii_digit() {
            if !text.is_empty() {
                out.push((1, 0, std::mem::take(&mut text)));
            }
            digits.push(c);
        } else {
            if !digits.is_empty() {
                out.push((
                    0,
                    digits.parse().unwrap_or(u64::MAX),
                    std::mem::take(&mut digits),
                ));
            }
            text.push(c);
        }
    }
    if !digits.is_empty() {
        out.push((0, digits.parse().unwrap_or(u64::MAX), digits));
    }
    if !text.is_empty() {
        out.push((1, 0, text));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn natural_order() {
        let mut v = vec!["f10.json", "f2.json", "f1.json"];
        v.sort_by_key(|s| natural_key(s));
        assert_eq!(v, ["f1.json", "f2.json", "f10.json"]);
    }

    #[test]
    fn openpose_keeps_the_most_confident_person() {
        let a: Vec<f64> = (0..25).flat_map(|i| [i as f64, 1.0, 0.2]).collect();
        let b: Vec<f64> = (0..25).flat_map(|i| [i as f64, 2.0, 0.9]).collect();
        let text =
            serde_json::json!({"people": [{"pose_keypoints_2d": a}, {"pose_keypoints_2d": b}]})
                .to_string();
        let kp = parse_keypoints(&text, None, None).unwrap();
        assert_eq!(kp.len(), 1);
        assert_eq!(kp[0].format, KeypointFormat::OpenPose25);
        assert_eq!(kp[0].get("LHip").unwrap(), [12.0, 2.0]);
        let empty = parse_keypoints(r#"{"people": []}"#, None, None).unwrap();
        assert!(empty[0].scores.iter().all(|&s| s == 0.0));
    }

    #[test]
    fn mediapipe_normalised_to_pixels() {
        let lm: Vec<Value> = (0..33)
            .map(|i| serde_json::json!({"x": 0.5, "y": i as f64 / 100.0, "visibility": 0.9}))
            .collect();
        let text = serde_json::json!({"image_width": 200, "image_height": 100, "landmarks": lm})
            .to_string();
        let kp = parse_keypoints(&text, None, None).unwrap();
        assert_eq!(kp[0].format, KeypointFormat::MediaPipe33);
        assert_eq!(kp[0].get("left_hip").unwrap(), [100.0, 23.0]);
        assert_eq!(kp[0].scores[0], 0.9);
    }
}
