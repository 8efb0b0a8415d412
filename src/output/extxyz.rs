//! Snapshots as extended XYZ (`snapshots.extxyz`, frames appended), the
//! format OVITO and ASE read: per frame a line with the particle count, a
//! comment line of `key=value` pairs (values with spaces in double quotes),
//! then one line per particle with the columns that `Properties` names as
//! `name:type:count` triples (S string, R real, I integer, L logical).
//!
//! A frame here is a replica's configuration at the end of an interval:
//!
//! ```text
//! 1283
//! Lattice="60.0 0.0 0.0 0.0 60.0 0.0 0.0 0.0 1.0" Properties=species:S:1:pos:R:3:velo:R:3:radius:R:1:kind:S:1 Time=10.02 pbc="T T F" frame=0 replica=0 engine=event grains=1281 intruders=2 time_unit=t0 length_unit=d velocity_unit=sqrt(e0/m)
//! Ar 12.5 3.25 0.0 0.91 -1.2 0.0 0.5 grain
//! ...
//! Xe 20.0 30.0 0.0 0.0 0.0 0.0 4.0 intruder
//! ```
//!
//! Positions in d (z = 0: the box is 2D, its third lattice vector a unit
//! thickness, not periodic), velocities in √(e0/m), radii in d, `Time` in
//! t0 of measured time. `species` holds element symbols (Ar for grains, Xe
//! for intruders) for readers such as ASE that require them; the kind is in
//! its own column. Grains come first, then the intruders in scene order;
//! the event engine keeps its grains sorted by cell, so a grain's line may
//! change between frames. Numbers are written in Rust's shortest form that
//! reads back to the same f64.

use std::io::{BufRead, Seek, Write};
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::physics::Vec2;
use crate::scene::Scene;

/// File name of a run's snapshots inside its folder.
pub const SNAPSHOT_FILE: &str = "snapshots.extxyz";

/// The `Properties` of every frame written.
pub const PROPERTIES: &str = "species:S:1:pos:R:3:velo:R:3:radius:R:1:kind:S:1";

/// What a particle is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A grain (diameter d).
    Grain,
    /// An immobile intruder.
    Intruder,
}

impl Kind {
    /// The `kind` column's word.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Grain => "grain",
            Kind::Intruder => "intruder",
        }
    }

    /// The `species` column's element symbol.
    pub fn species(self) -> &'static str {
        match self {
            Kind::Grain => "Ar",
            Kind::Intruder => "Xe",
        }
    }
}

/// One particle of a frame (d, √(e0/m)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Particle {
    /// Grain or intruder.
    pub kind: Kind,
    /// Position (d).
    pub pos: [f64; 2],
    /// Velocity (√(e0/m)).
    pub vel: [f64; 2],
    /// Radius (d).
    pub radius: f64,
}

/// One configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Measured time (t0).
    pub time: f64,
    /// Box Lx, Ly (d).
    pub size: [f64; 2],
    /// The particles.
    pub particles: Vec<Particle>,
}

impl Frame {
    /// A replica's configuration: grain positions (d) and velocities
    /// (internal units) of `scene`, then its intruders, at measured time
    /// `time_t0`.
    pub fn of(scene: &Scene, time_t0: f64, positions: &[Vec2], velocities: &[Vec2]) -> Frame {
        let speed = scene.units.speed();
        let mut particles: Vec<Particle> = positions
            .iter()
            .zip(velocities)
            .map(|(p, v)| Particle {
                kind: Kind::Grain,
                pos: [p.x, p.y],
                vel: [v.x / speed, v.y / speed],
                radius: 0.5,
            })
            .collect();
        particles.extend(scene.intruders.iter().map(|i| Particle {
            kind: Kind::Intruder,
            pos: [i.x, i.y],
            vel: [0.0, 0.0],
            radius: 0.5 * i.diameter,
        }));
        Frame {
            time: time_t0,
            size: [scene.lx, scene.ly],
            particles,
        }
    }

    /// The frame as extended XYZ text; `info` adds `key=value` pairs to the
    /// comment line (values without spaces or quotes).
    pub fn to_text(&self, info: &[(&str, String)]) -> String {
        use std::fmt::Write as _;
        let mut s = String::with_capacity(64 * self.particles.len() + 400);
        let grains = self
            .particles
            .iter()
            .filter(|p| p.kind == Kind::Grain)
            .count();
        let _ = writeln!(s, "{}", self.particles.len());
        let _ = write!(
            s,
            "Lattice=\"{:?} 0.0 0.0 0.0 {:?} 0.0 0.0 0.0 1.0\" Properties={PROPERTIES} Time={:?} pbc=\"T T F\"",
            self.size[0], self.size[1], self.time
        );
        for (k, v) in info {
            let _ = write!(s, " {k}={v}");
        }
        let _ = writeln!(
            s,
            " grains={grains} intruders={} time_unit=t0 length_unit=d velocity_unit=sqrt(e0/m)",
            self.particles.len() - grains
        );
        for p in &self.particles {
            let _ = writeln!(
                s,
                "{} {:?} {:?} 0.0 {:?} {:?} 0.0 {:?} {}",
                p.kind.species(),
                p.pos[0],
                p.pos[1],
                p.vel[0],
                p.vel[1],
                p.radius,
                p.kind.name()
            );
        }
        s
    }
}

/// A run's snapshot file, appended frame by frame (each flushed to the
/// file at once, so a killed run leaves every frame it wrote).
#[derive(Debug)]
pub struct SnapshotFile {
    path: PathBuf,
    file: std::fs::File,
    bytes: u64,
}

impl SnapshotFile {
    /// Opens `path` holding the first `keep` bytes of an earlier session
    /// (0: a fresh, empty file). A file shorter than `keep` cannot be
    /// continued: bad input naming it.
    pub fn open(path: &Path, keep: u64) -> Result<Self> {
        let io = |e| Error::io(path, e);
        let mut file = if keep == 0 {
            std::fs::File::create(path).map_err(io)?
        } else {
            let f = std::fs::OpenOptions::new()
                .read(true)
                .write(true)
                .open(path)
                .map_err(|e| {
                    Error::input(
                        path.display().to_string(),
                        format!(
                            "cannot reopen the snapshots the checkpoint counts ({keep} bytes): {e}"
                        ),
                    )
                })?;
            let len = f.metadata().map_err(io)?.len();
            if len < keep {
                return Err(Error::input(
                    path.display().to_string(),
                    format!(
                        "holds {len} bytes, fewer than the {keep} the checkpoint counts: the \
                         snapshots were cut or replaced"
                    ),
                ));
            }
            f.set_len(keep).map_err(io)?;
            f
        };
        file.seek(std::io::SeekFrom::Start(keep)).map_err(io)?;
        Ok(SnapshotFile {
            path: path.to_path_buf(),
            file,
            bytes: keep,
        })
    }

    /// Appends one frame's text; returns the file's length after it.
    pub fn append(&mut self, text: &str) -> Result<u64> {
        self.file
            .write_all(text.as_bytes())
            .and_then(|_| self.file.flush())
            .map_err(|e| Error::io(&self.path, e))?;
        self.bytes += text.len() as u64;
        Ok(self.bytes)
    }
}

/// Reads the frames of an extended XYZ file one by one (the columns are
/// found by name from each frame's `Properties`; `pos`, `radius` and either
/// `kind` or `species` are required, `velo` is optional).
pub struct FrameReader<R: BufRead> {
    lines: std::io::Lines<R>,
    line: usize,
    origin: String,
}

impl FrameReader<std::io::BufReader<std::fs::File>> {
    /// A reader of the file at `path`.
    pub fn open(path: &Path) -> Result<Self> {
        let f = std::fs::File::open(path).map_err(|e| {
            Error::input(
                path.display().to_string(),
                format!("cannot read the snapshot file: {e}"),
            )
        })?;
        Ok(FrameReader::new(
            std::io::BufReader::new(f),
            &path.display().to_string(),
        ))
    }
}

impl<R: BufRead> FrameReader<R> {
    /// A reader of `input`, named `origin` in errors.
    pub fn new(input: R, origin: &str) -> Self {
        FrameReader {
            lines: input.lines(),
            line: 0,
            origin: origin.to_string(),
        }
    }

    fn bad(&self, why: impl std::fmt::Display) -> Error {
        Error::input(
            self.origin.clone(),
            format!("line {}: not an extended XYZ frame: {why}", self.line),
        )
    }

    fn next_line(&mut self) -> Result<Option<String>> {
        match self.lines.next() {
            None => Ok(None),
            Some(Ok(l)) => {
                self.line += 1;
                Ok(Some(l))
            }
            Some(Err(e)) => Err(Error::io(&self.origin, e)),
        }
    }

    /// The next frame, or `None` at the end of the file.
    pub fn next_frame(&mut self) -> Result<Option<Frame>> {
        let count = loop {
            match self.next_line()? {
                None => return Ok(None),
                Some(l) if l.trim().is_empty() => continue,
                Some(l) => break l,
            }
        };
        let n: usize = count
            .trim()
            .parse()
            .map_err(|_| self.bad(format!("expected a particle count, got `{}`", count.trim())))?;
        let comment = self
            .next_line()?
            .ok_or_else(|| self.bad("the file ends before the comment line"))?;
        let info = parse_comment(&comment).map_err(|e| self.bad(e))?;
        let get = |k: &str| {
            info.iter()
                .find(|(a, _)| a.eq_ignore_ascii_case(k))
                .map(|x| &x.1)
        };
        let lattice: Vec<f64> = get("Lattice")
            .ok_or_else(|| self.bad("no Lattice"))?
            .split_whitespace()
            .map(|v| v.parse::<f64>())
            .collect::<std::result::Result<_, _>>()
            .map_err(|_| self.bad("Lattice is not nine numbers"))?;
        if lattice.len() != 9 {
            return Err(self.bad("Lattice is not nine numbers"));
        }
        let time = get("Time").and_then(|t| t.parse().ok()).unwrap_or(f64::NAN);
        let props = get("Properties").ok_or_else(|| self.bad("no Properties"))?;
        let columns = parse_properties(props).map_err(|e| self.bad(e))?;
        let find = |name: &str| columns.iter().find(|c| c.0 == name).map(|c| (c.1, c.2));
        let pos = find("pos").ok_or_else(|| self.bad("Properties has no pos"))?;
        let radius = find("radius").ok_or_else(|| self.bad("Properties has no radius"))?;
        let velo = find("velo");
        let kind = find("kind");
        let species = find("species");
        if kind.is_none() && species.is_none() {
            return Err(self.bad("Properties has neither kind nor species"));
        }
        let width: usize = columns.iter().map(|c| c.2).sum();
        let mut particles = Vec::with_capacity(n);
        for _ in 0..n {
            let l = self.next_line()?.ok_or_else(|| {
                self.bad(format!("the file ends within a frame of {n} particles"))
            })?;
            let f: Vec<&str> = l.split_whitespace().collect();
            if f.len() != width {
                return Err(self.bad(format!("{} columns, Properties names {width}", f.len())));
            }
            let num = |at: usize| {
                f[at]
                    .parse::<f64>()
                    .map_err(|_| self.bad(format!("`{}` is not a number", f[at])))
            };
            let intruder = match (kind, species) {
                (Some((k, _)), _) => f[k] == "intruder",
                (None, Some((s, _))) => f[s] == Kind::Intruder.species(),
                _ => false,
            };
            particles.push(Particle {
                kind: if intruder {
                    Kind::Intruder
                } else {
                    Kind::Grain
                },
                pos: [num(pos.0)?, num(pos.0 + 1)?],
                vel: match velo {
                    Some((v, _)) => [num(v)?, num(v + 1)?],
                    None => [0.0, 0.0],
                },
                radius: num(radius.0)?,
            });
        }
        Ok(Some(Frame {
            time,
            size: [lattice[0], lattice[4]],
            particles,
        }))
    }
}

/// The `key=value` pairs of a comment line (a value may be double-quoted).
fn parse_comment(line: &str) -> std::result::Result<Vec<(String, String)>, String> {
    let mut out = Vec::new();
    let mut rest = line.trim_start();
    while !rest.is_empty() {
        let eq = rest
            .find('=')
            .ok_or_else(|| format!("`{rest}` is not key=value"))?;
        let key = rest[..eq].trim().to_string();
        if key.is_empty() || key.contains(char::is_whitespace) {
            return Err(format!("bad key before `{}`", &rest[eq..]));
        }
        let after = &rest[eq + 1..];
        let (value, next) = if let Some(q) = after.strip_prefix('"') {
            let end = q.find('"').ok_or("an unterminated quoted value")?;
            (q[..end].to_string(), &q[end + 1..])
        } else {
            let end = after.find(char::is_whitespace).unwrap_or(after.len());
            (after[..end].to_string(), &after[end..])
        };
        out.push((key, value));
        rest = next.trim_start();
    }
    Ok(out)
}

/// `name:type:count:...` as (name, first column, count).
fn parse_properties(p: &str) -> std::result::Result<Vec<(String, usize, usize)>, String> {
    let parts: Vec<&str> = p.split(':').collect();
    if parts.len() % 3 != 0 {
        return Err(format!("Properties `{p}` is not name:type:count triples"));
    }
    let mut at = 0;
    let mut out = Vec::new();
    for t in parts.chunks(3) {
        let count: usize = t[2]
            .parse()
            .map_err(|_| format!("Properties count `{}` is not a number", t[2]))?;
        out.push((t[0].to_string(), at, count));
        at += count;
    }
    Ok(out)
}
