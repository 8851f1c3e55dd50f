//! Container decoding through the `ffmpeg` and `ffprobe` programs, for builds without the
//! linked FFmpeg (the portable wheel) or when asked for (`Backend::Cli`).
//!
//! `ffprobe` gives the stream facts; `ffmpeg -fps_mode passthrough -vf showinfo -pix_fmt gray
//! -f rawvideo pipe:1` writes every decoded frame, in presentation order and at native size
//! (`-noautorotate`, like the native backend), while `showinfo` logs each frame's `pts_time` on
//! stderr, which a thread parses. The programs are `AUGMG_FFMPEG` / `AUGMG_FFPROBE` if set
//! (ffprobe defaults to the one beside `AUGMG_FFMPEG`), else `ffmpeg` / `ffprobe` on `PATH`.
//! Needs FFmpeg >= 5.1 (`-fps_mode`).

use std::collections::VecDeque;
use std::ffi::OsString;
use std::io::{BufRead, BufReader, ErrorKind, Read};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdout, Command, Stdio};
use std::sync::mpsc::{channel, Receiver};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

use super::error::VideoError;
use super::frames::SourceKind;
use super::source::{tag_seconds, Declared, FrameReader, RawFrame, StreamInfo};

/// Paths of the `ffmpeg` and `ffprobe` programs this backend runs.
pub fn programs() -> (PathBuf, PathBuf) {
    let ffmpeg = std::env::var_os("AUGMG_FFMPEG").map(PathBuf::from);
    let ffprobe = std::env::var_os("AUGMG_FFPROBE")
        .map(PathBuf::from)
        .or_else(|| {
            let beside = ffmpeg.as_ref()?.with_file_name(if cfg!(windows) {
                "ffprobe.exe"
            } else {
                "ffprobe"
            });
            beside.is_file().then_some(beside)
        });
    (
        ffmpeg.unwrap_or_else(|| "ffmpeg".into()),
        ffprobe.unwrap_or_else(|| "ffprobe".into()),
    )
}

/// Whether the `ffmpeg` and `ffprobe` programs can be run.
pub fn available() -> bool {
    let (ffmpeg, ffprobe) = programs();
    [ffmpeg, ffprobe].iter().all(|p| {
        Command::new(p)
            .arg("-version")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .map(|s| s.success())
            .unwrap_or(false)
    })
}

/// `file:` keeps FFmpeg from reading a path as an option or a protocol URL.
fn file_url(path: &Path) -> OsString {
    let mut s = OsString::from("file:");
    s.push(path.as_os_str());
    s
}

fn spawn_error(path: &Path, program: &Path, e: std::io::Error) -> VideoError {
    if e.kind() == ErrorKind::NotFound {
        VideoError::Backend {
            file: path.to_path_buf(),
            message: format!(
                "this build has no linked FFmpeg and the program {} was not found; install \
                 FFmpeg, set AUGMG_FFMPEG, or convert the video to a PNG sequence",
                program.display()
            ),
        }
    } else {
        VideoError::open(path, format!("cannot run {}: {e}", program.display()))
    }
}

fn parse_rate(s: &str) -> f64 {
    let mut it = s.split('/');
    let n: f64 = it.next().and_then(|v| v.trim().parse().ok()).unwrap_or(0.0);
    let d: f64 = it.next().and_then(|v| v.trim().parse().ok()).unwrap_or(1.0);
    if n > 0.0 && d > 0.0 {
        n / d
    } else {
        0.0
    }
}

struct Probe {
    codec: String,
    width: u32,
    height: u32,
    fps: f64,
    declared: Declared,
}

fn probe(path: &Path, ffprobe: &Path) -> Result<Probe, VideoError> {
    let out = Command::new(ffprobe)
        .args(["-v", "error", "-select_streams", "v:0", "-show_entries"])
        .arg(
            "stream=codec_name,width,height,avg_frame_rate,r_frame_rate,nb_frames,duration\
             :stream_tags=DURATION:format=duration,nb_streams",
        )
        .args(["-of", "json"])
        .arg(file_url(path))
        .stdin(Stdio::null())
        .output()
        .map_err(|e| spawn_error(path, ffprobe, e))?;
    let stderr = String::from_utf8_lossy(&out.stderr).trim().to_string();
    if !out.status.success() {
        let url = file_url(path).to_string_lossy().into_owned();
        let msg = stderr.replace(&format!("{url}: "), "");
        return Err(VideoError::open(
            path,
            msg.lines().last().unwrap_or("ffprobe failed"),
        ));
    }
    let json: serde_json::Value = serde_json::from_slice(&out.stdout)
        .map_err(|e| VideoError::open(path, format!("unreadable ffprobe output: {e}")))?;
    let s = json
        .get("streams")
        .and_then(|v| v.get(0))
        .ok_or_else(|| VideoError::open(path, "no video stream"))?;
    let text = |k: &str| s.get(k).and_then(|v| v.as_str()).unwrap_or("").to_string();
    let num = |k: &str| s.get(k).and_then(|v| v.as_u64()).unwrap_or(0);
    let width = num("width") as u32;
    let height = num("height") as u32;
    if width == 0 || height == 0 {
        return Err(VideoError::open(path, "video stream has no frame size"));
    }
    let fps = match parse_rate(&text("avg_frame_rate")) {
        f if f > 0.0 => f,
        _ => parse_rate(&text("r_frame_rate")),
    };
    let counted: usize = text("nb_frames").parse().unwrap_or(0);
    let declared = if counted > 0 {
        Declared {
            frames: counted,
            estimated: false,
        }
    } else {
        // Containers without a count (Matroska): the stream's duration, its DURATION tag,
        // or the file's when the video is the only stream, as the linked backend reads it.
        let format = json.get("format");
        let seconds = text("duration")
            .parse::<f64>()
            .ok()
            .or_else(|| {
                s.get("tags")
                    .and_then(|t| t.get("DURATION"))
                    .and_then(|v| v.as_str())
                    .and_then(tag_seconds)
            })
            .or_else(|| {
                let only = format
                    .and_then(|f| f.get("nb_streams"))
                    .and_then(|v| v.as_u64());
                let whole = format
                    .and_then(|f| f.get("duration"))
                    .and_then(|v| v.as_str())
                    .and_then(|d| d.parse::<f64>().ok());
                whole.filter(|_| only == Some(1))
            });
        Declared::from_duration(seconds, fps)
    };
    Ok(Probe {
        codec: text("codec_name"),
        width,
        height,
        fps,
        declared,
    })
}

#[derive(Default)]
struct Log {
    /// (frames logged so far, message) for lines that report damage.
    errors: Vec<(usize, String)>,
    tail: VecDeque<String>,
}

const DAMAGE: [&str; 5] = [
    "error while decoding",
    "partial file",
    "invalid data found",
    "corrupt",
    "truncat",
];

/// Whether an ffmpeg log line reports damage. Stream headers and indented metadata are
/// skipped, and the file's own name is removed first (it may contain any word).
fn is_damage(line: &str, url: &str) -> bool {
    if line.starts_with(char::is_whitespace)
        || ["Input #", "Output #", "Stream mapping"]
            .iter()
            .any(|p| line.starts_with(p))
    {
        return false;
    }
    let lower = line.replace(url, "").to_ascii_lowercase();
    DAMAGE.iter().any(|d| lower.contains(d))
}

fn pts_time(line: &str) -> Option<f64> {
    let rest = &line[line.find("pts_time:")? + "pts_time:".len()..];
    rest.split_whitespace().next()?.parse().ok()
}

/// The running `ffmpeg` process and the thread that reads its log.
struct Running {
    child: Child,
    stdout: BufReader<ChildStdout>,
    times: Receiver<f64>,
    thread: Option<JoinHandle<()>>,
}

/// Decodes a container with the `ffmpeg` program (started at the first frame).
pub(crate) struct CliReader {
    path: PathBuf,
    ffmpeg: PathBuf,
    channels: usize,
    target: Option<(u32, u32)>,
    running: Option<Running>,
    log: Arc<Mutex<Log>>,
    frame_len: usize,
    declared: Declared,
    frames_out: usize,
    info: StreamInfo,
}

impl CliReader {
    /// Probes `path`; `channels` is 1 (gray) or 3 (RGB).
    pub(crate) fn open(path: &Path, channels: usize) -> Result<Self, VideoError> {
        let (ffmpeg, ffprobe) = programs();
        let p = probe(path, &ffprobe)?;
        Ok(CliReader {
            path: path.to_path_buf(),
            ffmpeg,
            channels,
            target: None,
            running: None,
            log: Arc::new(Mutex::new(Log::default())),
            frame_len: 0,
            declared: p.declared,
            frames_out: 0,
            info: StreamInfo {
                kind: SourceKind::Container,
                codec: p.codec,
                width: p.width,
                height: p.height,
                fps: p.fps,
                backend: "ffmpeg-cli",
            },
        })
    }

    fn size(&self) -> (u32, u32) {
        self.target.unwrap_or((self.info.width, self.info.height))
    }

    fn start(&mut self) -> Result<(), VideoError> {
        let (w, h) = self.size();
        let filter = match self.target {
            // The same swscale call as the native backend's (area filter).
            Some(_) => format!("showinfo,scale={w}:{h}:flags=area"),
            None => "showinfo".to_string(),
        };
        let mut child = Command::new(&self.ffmpeg)
            .args(["-nostdin", "-hide_banner", "-nostats", "-loglevel", "info"])
            .arg("-noautorotate")
            .arg("-i")
            .arg(file_url(&self.path))
            .args(["-map", "0:v:0", "-an", "-sn", "-dn"])
            .args(["-fps_mode", "passthrough", "-vf", &filter])
            .args([
                "-pix_fmt",
                if self.channels == 1 { "gray" } else { "rgb24" },
            ])
            .args(["-f", "rawvideo", "pipe:1"])
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| spawn_error(&self.path, &self.ffmpeg, e))?;
        let stdout = BufReader::with_capacity(1 << 20, child.stdout.take().expect("piped"));
        let stderr = child.stderr.take().expect("piped");
        let (tx, rx) = channel();
        let log = Arc::clone(&self.log);
        let url = file_url(&self.path).to_string_lossy().into_owned();
        let thread = std::thread::spawn(move || {
            let mut seen = 0usize;
            for line in BufReader::new(stderr).lines() {
                let Ok(line) = line else { break };
                if line.contains("Parsed_showinfo") {
                    if let Some(t) = pts_time(&line) {
                        seen += 1;
                        let _ = tx.send(t);
                    }
                    continue;
                }
                let mut log = log.lock().unwrap_or_else(|e| e.into_inner());
                if is_damage(&line, &url) {
                    log.errors.push((seen, line.trim().to_string()));
                }
                log.tail.push_back(line);
                if log.tail.len() > 12 {
                    log.tail.pop_front();
                }
            }
        });
        self.frame_len = w as usize * h as usize * self.channels;
        self.running = Some(Running {
            child,
            stdout,
            times: rx,
            thread: Some(thread),
        });
        Ok(())
    }

    fn stop(&mut self) -> Option<std::process::ExitStatus> {
        let run = self.running.as_mut()?;
        let status = run.child.wait().ok();
        if let Some(t) = run.thread.take() {
            let _ = t.join();
        }
        status
    }
}

impl FrameReader for CliReader {
    fn info(&self) -> &StreamInfo {
        &self.info
    }

    fn scale_to(&mut self, size: (u32, u32)) {
        if self.running.is_none() && size != (self.info.width, self.info.height) {
            self.target = Some(size);
        }
    }

    fn next_frame(&mut self) -> Result<Option<RawFrame>, VideoError> {
        if self.running.is_none() {
            self.start()?;
        }
        let (width, height) = self.size();
        let run = self.running.as_mut().expect("started above");
        let mut data = vec![0u8; self.frame_len];
        let mut filled = 0;
        while filled < data.len() {
            match run.stdout.read(&mut data[filled..]) {
                Ok(0) => break,
                Ok(n) => filled += n,
                Err(e) if e.kind() == ErrorKind::Interrupted => {}
                Err(e) => {
                    return Err(VideoError::decode(
                        &self.path,
                        self.frames_out,
                        format!("reading ffmpeg output: {e}"),
                    ))
                }
            }
        }
        if filled == 0 {
            return Ok(None);
        }
        if filled < data.len() {
            return Err(VideoError::decode(
                &self.path,
                self.frames_out,
                format!(
                    "ffmpeg output ends inside a frame ({filled} of {} bytes)",
                    data.len()
                ),
            ));
        }
        let time = run.times.recv().ok();
        self.frames_out += 1;
        Ok(Some(RawFrame {
            time,
            width,
            height,
            data,
        }))
    }

    fn finish(&mut self, decoded: usize) -> Result<(), VideoError> {
        let status = self.stop();
        let log = self.log.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(s) = status.filter(|s| !s.success()) {
            let tail: Vec<&str> = log.tail.iter().map(|s| s.trim()).collect();
            return Err(VideoError::decode(
                &self.path,
                decoded,
                format!("ffmpeg failed ({s}): {}", tail.join(" | ")),
            ));
        }
        self.declared.check(&self.path, decoded, 0)?;
        if let Some((frame, msg)) = log.errors.first() {
            return Err(VideoError::decode(&self.path, *frame, msg.clone()));
        }
        Ok(())
    }
}

impl Drop for CliReader {
    fn drop(&mut self) {
        if let Some(run) = self.running.as_mut() {
            if run.thread.is_some() {
                let _ = run.child.kill();
                self.stop();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn damage_lines() {
        let url = "file:/tmp/test_truncated_corrupt/x.mp4";
        assert!(!is_damage(
            &format!("Input #0, mov,mp4,m4a,3gp,3g2,mj2, from '{url}':"),
            url
        ));
        assert!(!is_damage("    title           : corrupt", url));
        assert!(is_damage(
            "[mov,mp4,m4a,3gp,3g2,mj2 @ 0x55] stream 0, offset 0x4202d: partial file",
            url
        ));
        assert!(is_damage(
            "Error while decoding stream #0:0: Invalid data found when processing input",
            url
        ));
        assert_eq!(
            pts_time("[Parsed_showinfo_0 @ 0x5] n:   3 pts:   1536 pts_time:0.05    duration:256"),
            Some(0.05)
        );
    }
}
