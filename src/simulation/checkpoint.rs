//! Checkpoints: everything needed to continue a run exactly (the scene, the
//! loop's position, the recorder's and samplers' sums, the engine's state),
//! in a file format that names the program version that wrote it.

use crate::engine::Snapshot;
use crate::error::{Error, Result};
use crate::observe::sampling::SamplersState;
use crate::observe::{RecorderState, Tally};
use crate::output;
use crate::scene::Scene;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// File name of a run's checkpoint inside its output folder.
pub const CHECKPOINT_FILE: &str = "checkpoint.bin";

/// Where the run loop stands, saved with each checkpoint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cursor {
    /// Engine time at the start of the run (internal units).
    pub begin: f64,
    /// Time reached (internal units).
    pub t: f64,
    /// Whether equilibration is over.
    pub measuring: bool,
    /// Equilibration intervals done.
    pub equilibration_chunks: u64,
    /// Index of the current measurement segment (window k, then the rest).
    pub segment: u64,
    /// Where the current segment started (internal units).
    pub segment_start: f64,
    /// Where the current segment was planned to end (internal units).
    pub segment_end: f64,
    /// Intervals the current segment is cut into; 0 before it starts.
    pub segment_chunks: u64,
    /// Intervals of the current segment done.
    pub chunk: u64,
    /// The current segment's tallies so far, one per replica.
    pub tallies: Vec<Tally>,
}

impl Cursor {
    pub(super) fn start(begin: f64) -> Self {
        Cursor {
            begin,
            t: begin,
            measuring: false,
            equilibration_chunks: 0,
            segment: 0,
            segment_start: begin,
            segment_end: begin,
            segment_chunks: 0,
            chunk: 0,
            tallies: Vec::new(),
        }
    }
}

/// Everything needed to continue a run exactly: the scene it belongs to,
/// the loop's position, the recorder's sums and the engine's state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// The resolved scene (TOML) of the run that wrote it.
    pub scene: String,
    /// Where the loop stood.
    pub cursor: Cursor,
    /// What the recorder had accumulated.
    pub recorder: RecorderState,
    /// What the configuration samplers had accumulated.
    pub samplers: SamplersState,
    /// The engine's state.
    pub snapshot: Snapshot,
    /// Wall-clock seconds spent up to this point.
    pub wall_seconds: f64,
    /// Where the run was resumed before (see [`RunOutcome::resumed_at`]).
    pub resumed_at: Vec<f64>,
}

/// First bytes of a checkpoint file.
const CHECKPOINT_MAGIC: &[u8; 20] = b"casimir checkpoint\n\0";
/// Format version of the checkpoint file: the magic, this version, the
/// program version that wrote it (only that version reads it: the engines'
/// state and rounding may change between versions, so a resumed run would
/// no longer be the uninterrupted one), the payload's length and FNV-1a
/// hash, and the payload in postcard (every number as its bits, so NaN, ±∞
/// and every f64 come back exactly, which JSON cannot do).
const CHECKPOINT_VERSION: u32 = 6;
/// The program version written into checkpoints and required of them.
pub const PROGRAM_VERSION: &str = env!("CARGO_PKG_VERSION");

impl Checkpoint {
    /// Measured time reached (t0 of the scene).
    pub fn measured_t0(&self, scene: &Scene) -> f64 {
        let eq_end = self.cursor.begin + scene.equilibration;
        ((self.cursor.t - eq_end) / scene.units.time).max(0.0)
    }

    /// Writes the checkpoint to `path` atomically (a temporary file beside
    /// it, synced, then renamed over it).
    pub fn write(&self, path: &Path) -> Result<()> {
        let payload = postcard::to_stdvec(self)
            .map_err(|e| Error::Runtime(format!("cannot encode a checkpoint: {e}")))?;
        let mut bytes = Vec::with_capacity(payload.len() + 64);
        bytes.extend_from_slice(CHECKPOINT_MAGIC);
        bytes.extend_from_slice(&CHECKPOINT_VERSION.to_le_bytes());
        bytes.extend_from_slice(&(PROGRAM_VERSION.len() as u32).to_le_bytes());
        bytes.extend_from_slice(PROGRAM_VERSION.as_bytes());
        bytes.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        bytes.extend_from_slice(&fnv1a(&payload).to_le_bytes());
        bytes.extend_from_slice(&payload);
        output::write_atomic(path, &bytes)
    }

    /// Reads a checkpoint; `None` if there is no file. A file that is not a
    /// whole checkpoint of this format is bad input naming the file.
    pub fn read(path: &Path) -> Result<Option<Checkpoint>> {
        let bytes = match std::fs::read(path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(Error::io(path, e)),
        };
        let bad = |why: &str| Error::input(path.display().to_string(), why.to_string());
        let head = CHECKPOINT_MAGIC.len();
        if bytes.len() < head + 8 || &bytes[..head] != CHECKPOINT_MAGIC {
            return Err(bad("not a casimir checkpoint"));
        }
        let word = |at: usize, n: usize| {
            let mut b = [0u8; 8];
            b[..n].copy_from_slice(&bytes[at..at + n]);
            u64::from_le_bytes(b)
        };
        let version = word(head, 4) as u32;
        if version != CHECKPOINT_VERSION {
            return Err(bad(&format!(
                "checkpoint format {version} (an older casimir); this is casimir \
                 {PROGRAM_VERSION}, which reads format {CHECKPOINT_VERSION}: rerun the point \
                 with the version that wrote it, or start it again"
            )));
        }
        let vlen = word(head + 4, 4) as usize;
        let at = head + 8 + vlen;
        if bytes.len() < at + 16 {
            return Err(bad("checkpoint is truncated or damaged"));
        }
        let writer = String::from_utf8_lossy(&bytes[head + 8..at]);
        if writer != PROGRAM_VERSION {
            return Err(bad(&format!(
                "written by casimir {writer}; this is casimir {PROGRAM_VERSION}, which reads \
                 only its own checkpoints: resume with casimir {writer}, or start the run again"
            )));
        }
        let len = word(at, 8) as usize;
        let hash = word(at + 8, 8);
        let payload = &bytes[at + 16..];
        if payload.len() != len || fnv1a(payload) != hash {
            return Err(bad("checkpoint is truncated or damaged"));
        }
        postcard::from_bytes(payload)
            .map(Some)
            .map_err(|e| bad(&format!("cannot decode the checkpoint: {e}")))
    }

    /// Checks that this checkpoint can continue `scene`: the same scene but
    /// for `run.duration`, which may grow (an extension) but not fall below
    /// the time already measured. The error names the first differing key.
    pub fn check_resumes(&self, scene: &Scene) -> Result<()> {
        let parse = |text: &str| -> toml::Table { text.parse().unwrap_or_default() };
        let (mut was, mut now) = (parse(&self.scene), parse(&scene.to_toml()));
        for t in [&mut was, &mut now] {
            if let Some(toml::Value::Table(run)) = t.get_mut("run") {
                run.remove("duration");
            }
        }
        if let Some((key, a, b)) = first_difference(&was, &now, "") {
            return Err(Error::input(
                key,
                format!(
                    "is {b} but the run being resumed has {a}; only run.duration may change \
                     (start a new run in another folder instead)"
                ),
            ));
        }
        let done = self.measured_t0(scene);
        let planned = scene.duration / scene.units.time;
        if planned < done * (1.0 - 1e-12) {
            return Err(Error::input(
                "run.duration",
                format!(
                    "must be at least the {done} t0 the run has already measured to resume it, \
                     got {planned}"
                ),
            ));
        }
        Ok(())
    }
}

/// The first key (dotted) where two tables differ, with both values.
fn first_difference(
    a: &toml::Table,
    b: &toml::Table,
    prefix: &str,
) -> Option<(String, String, String)> {
    let keys: std::collections::BTreeSet<&String> = a.keys().chain(b.keys()).collect();
    let show = |v: Option<&toml::Value>| v.map_or("nothing".to_string(), |v| v.to_string());
    for k in keys {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match (a.get(k), b.get(k)) {
            (Some(toml::Value::Table(x)), Some(toml::Value::Table(y))) => {
                if let Some(d) = first_difference(x, y, &key) {
                    return Some(d);
                }
            }
            (x, y) if x != y => return Some((key, show(x), show(y))),
            _ => {}
        }
    }
    None
}

/// 64-bit FNV-1a hash (to detect a damaged file).
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

#[cfg(test)]
mod tests {
    use serde::{Deserialize, Serialize};

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    enum Kind {
        A,
        B(f64),
        C { x: u8, y: Vec<i64> },
    }

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct Every {
        b: bool,
        f: Vec<f64>,
        g: f32,
        s: String,
        o: Option<u16>,
        n: Option<(i32, char)>,
        k: Vec<Kind>,
        m: std::collections::BTreeMap<String, u64>,
    }

    /// The payload encoding keeps every value bit for bit, non-finite
    /// floats and signed zeros included, and a truncated payload is refused
    /// rather than misread.
    #[test]
    fn values_round_trip_bit_for_bit() {
        let v = Every {
            b: true,
            f: vec![f64::NAN, f64::INFINITY, -0.0, 1e-310, 0.1 + 0.2],
            g: f32::NEG_INFINITY,
            s: "α = 0.8".into(),
            o: None,
            n: Some((-7, 'é')),
            k: vec![
                Kind::A,
                Kind::B(-1.5),
                Kind::C {
                    x: 3,
                    y: vec![i64::MIN],
                },
            ],
            m: [("a".to_string(), u64::MAX)].into_iter().collect(),
        };
        let bytes = postcard::to_stdvec(&v).unwrap();
        let back: Every = postcard::from_bytes(&bytes).unwrap();
        let bits = |e: &Every| e.f.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&back), bits(&v));
        assert_eq!(back.g.to_bits(), v.g.to_bits());
        assert_eq!(back.k, v.k);
        assert_eq!((back.b, back.o), (v.b, v.o));
        assert_eq!((back.s, back.n, back.m), (v.s, v.n, v.m));
        assert!(postcard::from_bytes::<Every>(&bytes[..bytes.len() - 1]).is_err());
    }
}
