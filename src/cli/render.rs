//! `casimir render SNAPSHOT [--frame K] --out FILE.png`: a picture of a
//! snapshot frame (grains coloured by speed, with a colour bar); `--out
//! FILE.gif` or `--out FOLDER` draws every frame (a GIF movie, or one PNG
//! per frame). Bad flags and unreadable snapshots exit with status 2
//! naming the flag or file, and write nothing.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::output::extxyz::{Frame, FrameReader};
use crate::output::figure::write_png;
use crate::output::render::{self, Image, RenderOptions};

/// Flags of `casimir render`.
#[derive(clap::Args, Debug, Clone)]
pub struct RenderArgs {
    /// The snapshot file (extended XYZ, e.g. a run's snapshots.extxyz).
    #[arg(value_name = "SNAPSHOT")]
    pub snapshot: PathBuf,
    /// Frame to draw, from 0 (negative: from the end, −1 the last); for a
    /// movie, the first frame.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub frame: i64,
    /// FILE.png (one frame), FILE.gif (a movie) or a folder (one PNG per frame).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Pixels of the box's longer side.
    #[arg(long, default_value_t = 640)]
    pub size: u32,
    /// Speed (√(e0/m)) at the top of the colour scale (default: the 99th
    /// percentile of the grains' speeds in the frames drawn).
    #[arg(long, allow_negative_numbers = true)]
    pub vmax: Option<f64>,
    /// For a movie: draw every S-th frame.
    #[arg(long, default_value_t = 1)]
    pub stride: usize,
    /// For a movie: at most this many frames.
    #[arg(long, default_value_t = 300)]
    pub max_frames: usize,
    /// For a GIF: hundredths of a second per frame.
    #[arg(long, default_value_t = 8)]
    pub delay: u16,
}

/// What `--out` asks for.
enum Target {
    Png(PathBuf),
    Gif(PathBuf),
    Folder(PathBuf),
}

fn target(out: &Path) -> Result<Target> {
    match out.extension().map(|e| e.to_string_lossy().to_lowercase()) {
        Some(e) if e == "png" => Ok(Target::Png(out.to_path_buf())),
        Some(e) if e == "gif" => Ok(Target::Gif(out.to_path_buf())),
        None => Ok(Target::Folder(out.to_path_buf())),
        Some(e) => Err(Error::input(
            "--out",
            format!("must end in .png, .gif or name a folder, got `.{e}`"),
        )),
    }
}

/// Runs `casimir render`.
pub fn run(a: &RenderArgs) -> Result<()> {
    let target = target(&a.out)?;
    if !(16..=8192).contains(&a.size) {
        return Err(Error::input(
            "--size",
            format!("must be in [16, 8192] pixels, got {}", a.size),
        ));
    }
    if let Some(v) = a.vmax {
        if !(v > 0.0 && v.is_finite()) {
            return Err(Error::input(
                "--vmax",
                format!("must be a speed > 0 √(e0/m), got {v}"),
            ));
        }
    }
    if a.stride == 0 {
        return Err(Error::input("--stride", "must be >= 1, got 0"));
    }
    if a.max_frames == 0 {
        return Err(Error::input("--max-frames", "must be >= 1, got 0"));
    }
    // Frames are counted first (a bad --frame writes nothing), then read
    // again one at a time.
    let total = count_frames(&a.snapshot)?;
    let first = if a.frame < 0 {
        total as i64 + a.frame
    } else {
        a.frame
    };
    if total == 0 || first < 0 || first >= total as i64 {
        return Err(Error::input(
            "--frame",
            format!(
                "must be in [−{total}, {total}) for {} with {total} frames, got {}",
                a.snapshot.display(),
                a.frame
            ),
        ));
    }
    let first = first as usize;
    let wanted: Vec<usize> = match target {
        Target::Png(_) => vec![first],
        _ => (first..total)
            .step_by(a.stride)
            .take(a.max_frames)
            .collect(),
    };
    let frames = read_frames(&a.snapshot, &wanted)?;
    let vmax = a
        .vmax
        .unwrap_or_else(|| render::default_vmax(frames.iter().map(|f| &f.1)));
    let opts = RenderOptions { side: a.size, vmax };
    match target {
        Target::Png(path) => {
            let (k, f) = &frames[0];
            let img = render::render(f, *k, &opts)?;
            write_png(&path, img.width, img.height, &img.rgb)?;
            println!(
                "wrote {} (frame {k}, vmax {vmax:.4} √(e0/m))",
                path.display()
            );
        }
        Target::Folder(dir) => {
            std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
            for (k, f) in &frames {
                let img = render::render(f, *k, &opts)?;
                write_png(
                    &dir.join(format!("frame_{k:06}.png")),
                    img.width,
                    img.height,
                    &img.rgb,
                )?;
            }
            println!("wrote {} frames to {}", frames.len(), dir.display());
        }
        Target::Gif(path) => {
            let images: Vec<Image> = frames
                .iter()
                .map(|(k, f)| render::render(f, *k, &opts))
                .collect::<Result<_>>()?;
            write_gif(&path, &images, a.delay)?;
            println!("wrote {} ({} frames)", path.display(), images.len());
        }
    }
    Ok(())
}

fn count_frames(path: &Path) -> Result<usize> {
    let mut r = FrameReader::open(path)?;
    let mut n = 0;
    while r.next_frame()?.is_some() {
        n += 1;
    }
    Ok(n)
}

/// The frames numbered `wanted` (increasing), with their numbers.
fn read_frames(path: &Path, wanted: &[usize]) -> Result<Vec<(usize, Frame)>> {
    let mut r = FrameReader::open(path)?;
    let mut out = Vec::with_capacity(wanted.len());
    let mut k = 0;
    let mut next = wanted.iter().peekable();
    while let Some(&&w) = next.peek() {
        let Some(f) = r.next_frame()? else { break };
        if k == w {
            out.push((k, f));
            next.next();
        }
        k += 1;
    }
    Ok(out)
}

/// An animated GIF of equal-sized images (each quantised to its own
/// 256-colour palette), looping.
fn write_gif(path: &Path, images: &[Image], delay: u16) -> Result<()> {
    let io = |e: &dyn std::fmt::Display| Error::io(path, std::io::Error::other(e.to_string()));
    let Some(first) = images.first() else {
        return Ok(());
    };
    let (w, h) = (first.width as u16, first.height as u16);
    let mut bytes = Vec::new();
    {
        let mut enc = gif::Encoder::new(&mut bytes, w, h, &[]).map_err(|e| io(&e))?;
        enc.set_repeat(gif::Repeat::Infinite).map_err(|e| io(&e))?;
        for img in images {
            let mut f = gif::Frame::from_rgb_speed(w, h, &img.rgb, 10);
            f.delay = delay;
            enc.write_frame(&f).map_err(|e| io(&e))?;
        }
    }
    crate::output::write_atomic(path, &bytes)
}
