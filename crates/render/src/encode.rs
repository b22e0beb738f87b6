//! Frame sinks: GIF, animated PNG, MP4/WebM through an `ffmpeg` process, a directory of
//! numbered PNGs, or frames kept in memory.
//!
//! Every encoder here is deterministic: the same frames give the same bytes (GIF palettes come
//! from a median cut, not a randomised quantiser; PNG and ffmpeg output carry no timestamps —
//! ffmpeg is run with `-fflags +bitexact` and one thread). Files are written under a temporary
//! name next to the target and renamed when complete, so a failed render leaves no half file.

use std::fs::File;
use std::io::{BufWriter, Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};

use crate::{Error, Frame};

/// What a sink is told before the first frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VideoInfo {
    /// Frame width (pixels).
    pub width: u32,
    /// Frame height (pixels).
    pub height: u32,
    /// Frames per second.
    pub fps: f64,
    /// How many frames will follow.
    pub frames: usize,
}

/// Where rendered frames go: `begin` once, `frame` for each frame in order, `finish` once.
pub trait FrameSink {
    /// Prepare for `info.frames` frames of `info.width × info.height`.
    ///
    /// # Errors
    /// When the output cannot be created.
    fn begin(&mut self, info: &VideoInfo) -> Result<(), Error>;
    /// Take the next frame.
    ///
    /// # Errors
    /// When encoding or writing fails.
    fn frame(&mut self, frame: &Frame) -> Result<(), Error>;
    /// Complete the output.
    ///
    /// # Errors
    /// When the last write or the encoder's finish fails.
    fn finish(&mut self) -> Result<(), Error>;
}

/// Keeps every frame in memory.
impl FrameSink for Vec<Frame> {
    fn begin(&mut self, info: &VideoInfo) -> Result<(), Error> {
        self.reserve(info.frames);
        Ok(())
    }
    fn frame(&mut self, frame: &Frame) -> Result<(), Error> {
        self.push(frame.clone());
        Ok(())
    }
    fn finish(&mut self) -> Result<(), Error> {
        Ok(())
    }
}

/// The output formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum VideoFormat {
    /// Animated GIF (`gif` crate, a median-cut palette per frame).
    Gif,
    /// Animated PNG (`png` crate's APNG support), lossless RGB.
    Apng,
    /// H.264 MP4 through `ffmpeg`.
    Mp4,
    /// VP9 WebM through `ffmpeg`.
    Webm,
    /// A directory of `frame_00000.png`, `frame_00001.png`, …
    Frames,
}

impl VideoFormat {
    /// The format a path asks for: `.gif`, `.png` (animated), `.mp4`, `.webm`; a path ending in
    /// `/`, an existing directory or a path without an extension is a frames directory.
    ///
    /// # Errors
    /// [`Error::UnknownFormat`] for any other extension.
    pub fn from_path(path: &Path) -> Result<VideoFormat, Error> {
        let text = path.to_string_lossy();
        if text.ends_with('/') || path.is_dir() {
            return Ok(VideoFormat::Frames);
        }
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase());
        match ext.as_deref() {
            None => Ok(VideoFormat::Frames),
            Some("gif") => Ok(VideoFormat::Gif),
            Some("png" | "apng") => Ok(VideoFormat::Apng),
            Some("mp4") => Ok(VideoFormat::Mp4),
            Some("webm") => Ok(VideoFormat::Webm),
            Some(_) => Err(Error::UnknownFormat(path.to_path_buf())),
        }
    }

    /// A sink writing this format to `path`.
    ///
    /// # Errors
    /// [`Error::FfmpegMissing`] for MP4/WebM when `ffmpeg` is not on `PATH` (checked here,
    /// before any rendering).
    pub fn sink(self, path: &Path) -> Result<Box<dyn FrameSink>, Error> {
        Ok(match self {
            VideoFormat::Gif => Box::new(GifSink::new(path)),
            VideoFormat::Apng => Box::new(ApngSink::new(path)),
            VideoFormat::Mp4 | VideoFormat::Webm => Box::new(FfmpegSink::new(path, self)?),
            VideoFormat::Frames => Box::new(FramesDir::new(path)),
        })
    }
}

/// The sink for `path`'s format ([`VideoFormat::from_path`]).
///
/// # Errors
/// As [`VideoFormat::from_path`] and [`VideoFormat::sink`].
pub fn sink_for_path(path: &Path) -> Result<Box<dyn FrameSink>, Error> {
    VideoFormat::from_path(path)?.sink(path)
}

/// Where a render goes, as a front end names it: a video file `out` (its format from its
/// extension) or a directory of frames `frames`, exactly one of them; the target and its sink.
///
/// # Errors
/// [`Error::Request`] for neither or both, or a frames "extension" given as a video file; as
/// [`sink_for_path`].
pub fn sink_for_target<'a>(
    out: Option<&'a Path>,
    frames: Option<&'a Path>,
) -> Result<(&'a Path, Box<dyn FrameSink>), Error> {
    match (out, frames) {
        (Some(out), None) => {
            if VideoFormat::from_path(out)? == VideoFormat::Frames {
                return Err(Error::Request {
                    what: "--out",
                    reason: format!(
                        "{}: give a file ending in .gif, .png, .mp4 or .webm; for a directory of \
                         frames use --frames DIR",
                        out.display()
                    ),
                });
            }
            Ok((out, sink_for_path(out)?))
        }
        (None, Some(dir)) => Ok((dir, Box::new(FramesDir::new(dir)))),
        _ => Err(Error::Request {
            what: "the output:",
            reason: "give exactly one of --out FILE or --frames DIR".into(),
        }),
    }
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
    move |source| Error::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// `dir/.name.partial`: where a file is written before the rename.
fn partial_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "video".into());
    path.with_file_name(format!(".{name}.partial"))
}

/// A file written under its partial name, renamed into place by `commit`.
struct PartialFile {
    target: PathBuf,
    partial: PathBuf,
}

impl PartialFile {
    fn create(target: &Path) -> Result<(PartialFile, BufWriter<File>), Error> {
        if let Some(dir) = target.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(io_err(dir))?;
        }
        let partial = partial_path(target);
        let file = File::create(&partial).map_err(io_err(&partial))?;
        Ok((
            PartialFile {
                target: target.to_path_buf(),
                partial,
            },
            BufWriter::new(file),
        ))
    }

    fn commit(&self) -> Result<(), Error> {
        std::fs::rename(&self.partial, &self.target).map_err(io_err(&self.target))
    }
}

impl Drop for PartialFile {
    fn drop(&mut self) {
        // After a successful commit the partial file is gone and this does nothing.
        let _ = std::fs::remove_file(&self.partial);
    }
}

fn check_frame(info: Option<&VideoInfo>, frame: &Frame) -> Result<(), Error> {
    match info {
        None => Err(Error::request("frame", "sent before `begin`")),
        Some(i) if (i.width, i.height) != (frame.width, frame.height) => Err(Error::request(
            "frame",
            format!(
                "is {}×{} in a {}×{} video",
                frame.width, frame.height, i.width, i.height
            ),
        )),
        Some(_) => Ok(()),
    }
}

/// Per-frame delays in `unit`ths of a second whose running sum tracks `k/fps` (no drift).
fn delay(k: usize, fps: f64, unit: f64) -> u16 {
    let at = |k: usize| (k as f64 * unit / fps).round();
    (at(k + 1) - at(k)).clamp(1.0, f64::from(u16::MAX)) as u16
}

/// Animated GIF, looping forever.
pub struct GifSink {
    path: PathBuf,
    state: Option<(PartialFile, gif::Encoder<BufWriter<File>>, VideoInfo)>,
    index: Vec<u8>,
    k: usize,
}

impl GifSink {
    /// A GIF at `path` (created on `begin`).
    pub fn new(path: &Path) -> GifSink {
        GifSink {
            path: path.to_path_buf(),
            state: None,
            index: Vec::new(),
            k: 0,
        }
    }
}

fn gif_err(e: impl std::fmt::Display) -> Error {
    Error::Encode {
        format: "GIF",
        message: e.to_string(),
    }
}

impl FrameSink for GifSink {
    fn begin(&mut self, info: &VideoInfo) -> Result<(), Error> {
        let (w, h) = (
            u16::try_from(info.width).map_err(|_| Error::request("GIF width", "above 65535"))?,
            u16::try_from(info.height).map_err(|_| Error::request("GIF height", "above 65535"))?,
        );
        let (file, out) = PartialFile::create(&self.path)?;
        let mut enc = gif::Encoder::new(out, w, h, &[]).map_err(gif_err)?;
        enc.set_repeat(gif::Repeat::Infinite).map_err(gif_err)?;
        self.state = Some((file, enc, *info));
        self.k = 0;
        Ok(())
    }

    fn frame(&mut self, frame: &Frame) -> Result<(), Error> {
        check_frame(self.state.as_ref().map(|s| &s.2), frame)?;
        let Some((_, enc, info)) = self.state.as_mut() else {
            return Err(Error::request("frame", "sent before `begin`"));
        };
        let palette = crate::quantize::Palette::median_cut(&frame.rgba, 256);
        palette.index(&frame.rgba, &mut self.index);
        let mut f = gif::Frame::from_palette_pixels(
            frame.width as u16,
            frame.height as u16,
            std::mem::take(&mut self.index),
            palette.rgb(),
            None,
        );
        f.delay = delay(self.k, info.fps, 100.0);
        enc.write_frame(&f).map_err(gif_err)?;
        self.index = f.buffer.into_owned();
        self.k += 1;
        Ok(())
    }

    fn finish(&mut self) -> Result<(), Error> {
        let Some((file, enc, _)) = self.state.take() else {
            return Err(Error::request("finish", "called before `begin`"));
        };
        let mut out = enc.into_inner().map_err(gif_err)?;
        out.flush().map_err(io_err(&file.partial))?;
        drop(out);
        file.commit()
    }
}

/// Animated PNG (RGB, lossless), looping forever.
pub struct ApngSink {
    path: PathBuf,
    state: Option<(PartialFile, png::Writer<BufWriter<File>>)>,
    rgb: Vec<u8>,
}

impl ApngSink {
    /// An animated PNG at `path` (created on `begin`).
    pub fn new(path: &Path) -> ApngSink {
        ApngSink {
            path: path.to_path_buf(),
            state: None,
            rgb: Vec::new(),
        }
    }
}

fn png_err(e: impl std::fmt::Display) -> Error {
    Error::Encode {
        format: "PNG",
        message: e.to_string(),
    }
}

/// `1/fps` as the APNG delay fraction.
fn apng_delay(fps: f64) -> (u16, u16) {
    if fps.fract() == 0.0 && (1.0..=65535.0).contains(&fps) {
        (1, fps as u16)
    } else {
        ((1000.0 / fps).round().clamp(1.0, 65535.0) as u16, 1000)
    }
}

fn strip_alpha(rgba: &[u8], rgb: &mut Vec<u8>) {
    rgb.clear();
    rgb.extend(rgba.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]));
}

impl FrameSink for ApngSink {
    fn begin(&mut self, info: &VideoInfo) -> Result<(), Error> {
        let frames = u32::try_from(info.frames.max(1))
            .map_err(|_| Error::request("frame count", "too large for APNG"))?;
        let (file, out) = PartialFile::create(&self.path)?;
        let mut enc = png::Encoder::new(out, info.width, info.height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_animated(frames, 0).map_err(png_err)?;
        let (num, den) = apng_delay(info.fps);
        enc.set_frame_delay(num, den).map_err(png_err)?;
        let writer = enc.write_header().map_err(png_err)?;
        self.state = Some((file, writer));
        Ok(())
    }

    fn frame(&mut self, frame: &Frame) -> Result<(), Error> {
        let Some((_, writer)) = self.state.as_mut() else {
            return Err(Error::request("frame", "sent before `begin`"));
        };
        strip_alpha(&frame.rgba, &mut self.rgb);
        writer.write_image_data(&self.rgb).map_err(png_err)
    }

    fn finish(&mut self) -> Result<(), Error> {
        let Some((file, writer)) = self.state.take() else {
            return Err(Error::request("finish", "called before `begin`"));
        };
        writer.finish().map_err(png_err)?;
        file.commit()
    }
}

/// One still PNG (RGB) of `frame`.
///
/// # Errors
/// [`Error::Io`] / [`Error::Encode`] when writing fails.
pub fn write_png(path: &Path, frame: &Frame) -> Result<(), Error> {
    let (file, out) = PartialFile::create(path)?;
    let mut enc = png::Encoder::new(out, frame.width, frame.height);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc.write_header().map_err(png_err)?;
    let mut rgb = Vec::new();
    strip_alpha(&frame.rgba, &mut rgb);
    writer.write_image_data(&rgb).map_err(png_err)?;
    writer.finish().map_err(png_err)?;
    file.commit()
}

/// A directory of numbered PNG frames.
pub struct FramesDir {
    dir: PathBuf,
    k: usize,
    started: bool,
}

impl FramesDir {
    /// Frames in `dir` (created on `begin`; existing `frame_*.png` are overwritten).
    pub fn new(dir: &Path) -> FramesDir {
        FramesDir {
            dir: dir.to_path_buf(),
            k: 0,
            started: false,
        }
    }

    /// The file name of frame `k`.
    pub fn name(k: usize) -> String {
        format!("frame_{k:05}.png")
    }
}

impl FrameSink for FramesDir {
    fn begin(&mut self, _info: &VideoInfo) -> Result<(), Error> {
        std::fs::create_dir_all(&self.dir).map_err(io_err(&self.dir))?;
        self.k = 0;
        self.started = true;
        Ok(())
    }
    fn frame(&mut self, frame: &Frame) -> Result<(), Error> {
        if !self.started {
            return Err(Error::request("frame", "sent before `begin`"));
        }
        write_png(&self.dir.join(FramesDir::name(self.k)), frame)?;
        self.k += 1;
        Ok(())
    }
    fn finish(&mut self) -> Result<(), Error> {
        Ok(())
    }
}

/// MP4 (H.264) or WebM (VP9) written by an `ffmpeg` child process fed raw RGBA frames.
pub struct FfmpegSink {
    path: PathBuf,
    format: VideoFormat,
    child: Option<(
        PartialFile,
        Child,
        ChildStdin,
        std::thread::JoinHandle<String>,
    )>,
}

/// Whether `ffmpeg` runs.
pub fn ffmpeg_available() -> bool {
    Command::new("ffmpeg")
        .arg("-version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

impl FfmpegSink {
    /// An MP4 or WebM at `path`.
    ///
    /// # Errors
    /// [`Error::FfmpegMissing`] when `ffmpeg` is not on `PATH`; [`Error::Request`] for a
    /// format other than MP4 and WebM.
    pub fn new(path: &Path, format: VideoFormat) -> Result<FfmpegSink, Error> {
        if !matches!(format, VideoFormat::Mp4 | VideoFormat::Webm) {
            return Err(Error::request("ffmpeg format", format!("{format:?}")));
        }
        if !ffmpeg_available() {
            return Err(Error::FfmpegMissing(path.to_path_buf()));
        }
        Ok(FfmpegSink {
            path: path.to_path_buf(),
            format,
            child: None,
        })
    }
}

impl FrameSink for FfmpegSink {
    fn begin(&mut self, info: &VideoInfo) -> Result<(), Error> {
        let (file, _) = PartialFile::create(&self.path)?;
        let mut cmd = Command::new("ffmpeg");
        cmd.args(["-hide_banner", "-loglevel", "error", "-nostdin", "-y"])
            .args(["-f", "rawvideo", "-pix_fmt", "rgba"])
            .args(["-s", &format!("{}x{}", info.width, info.height)])
            .args(["-framerate", &format!("{}", info.fps)])
            .args(["-i", "-"])
            // 4:2:0 needs even sizes.
            .args(["-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2"])
            .args(["-pix_fmt", "yuv420p", "-threads", "1"]);
        match self.format {
            VideoFormat::Mp4 => cmd
                .args(["-c:v", "libx264", "-preset", "medium", "-crf", "20"])
                .args(["-f", "mp4"]),
            _ => cmd
                .args(["-c:v", "libvpx-vp9", "-b:v", "0", "-crf", "32"])
                .args(["-f", "webm"]),
        };
        cmd.args([
            "-fflags",
            "+bitexact",
            "-flags",
            "+bitexact",
            "-map_metadata",
            "-1",
        ])
        .arg(&file.partial)
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
        let mut child = cmd.spawn().map_err(|e| {
            if e.kind() == std::io::ErrorKind::NotFound {
                Error::FfmpegMissing(self.path.clone())
            } else {
                io_err(Path::new("ffmpeg"))(e)
            }
        })?;
        let (Some(stdin), Some(mut stderr)) = (child.stdin.take(), child.stderr.take()) else {
            return Err(Error::request("ffmpeg", "started without pipes"));
        };
        // Drain stderr on a thread so a chatty ffmpeg cannot block on a full pipe.
        let log = std::thread::spawn(move || {
            let mut s = String::new();
            let _ = stderr.read_to_string(&mut s);
            s
        });
        self.child = Some((file, child, stdin, log));
        Ok(())
    }

    fn frame(&mut self, frame: &Frame) -> Result<(), Error> {
        let Some((_, _, stdin, _)) = self.child.as_mut() else {
            return Err(Error::request("frame", "sent before `begin`"));
        };
        stdin.write_all(&frame.rgba).map_err(|e| Error::Ffmpeg {
            path: self.path.clone(),
            message: format!("it stopped taking frames ({e})"),
        })
    }

    fn finish(&mut self) -> Result<(), Error> {
        let Some((file, mut child, stdin, log)) = self.child.take() else {
            return Err(Error::request("finish", "called before `begin`"));
        };
        drop(stdin);
        let status = child.wait().map_err(io_err(Path::new("ffmpeg")))?;
        let log = log.join().unwrap_or_default();
        if !status.success() {
            let tail: String = log.lines().rev().take(5).collect::<Vec<_>>().join(" | ");
            return Err(Error::Ffmpeg {
                path: self.path.clone(),
                message: format!("{status}: {tail}"),
            });
        }
        file.commit()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_follow_the_extension() {
        let f = |p: &str| VideoFormat::from_path(Path::new(p));
        assert_eq!(f("a.gif").unwrap(), VideoFormat::Gif);
        assert_eq!(f("a.PNG").unwrap(), VideoFormat::Apng);
        assert_eq!(f("x/a.mp4").unwrap(), VideoFormat::Mp4);
        assert_eq!(f("a.webm").unwrap(), VideoFormat::Webm);
        assert_eq!(f("frames/").unwrap(), VideoFormat::Frames);
        assert_eq!(f("frames").unwrap(), VideoFormat::Frames);
        assert!(matches!(f("a.avi"), Err(Error::UnknownFormat(_))));
    }

    #[test]
    fn delays_add_up_without_drift() {
        let total: u32 = (0..300).map(|k| u32::from(delay(k, 30.0, 100.0))).sum();
        assert_eq!(total, 1000);
        assert_eq!(apng_delay(25.0), (1, 25));
        assert_eq!(apng_delay(29.97), (33, 1000));
    }
}
