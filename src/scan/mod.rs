//! Scans: many runs of one scene that differ in a few keys, as one unit of
//! work. A scan file (TOML, `version = 1`) names a base scene (`scene =
//! "file.toml"`, relative to the scan file, or `preset = "NAME"`), fixed
//! overrides in `[set]` and the keys to vary in `[vary]`, each a list; the
//! scan is their Cartesian product, the first key varying slowest and the
//! last fastest, in the order the file writes them. The built-in scans
//! ([`BUILTIN_NAMES`]) are unions of such products.
//!
//! `casimir scan` runs each point in its own folder, `DIR/points/NAME/`,
//! with the normal outputs of `casimir run`, its checkpoint and a `done`
//! marker, so that rerunning the scan skips finished points and resumes
//! the others, and a longer `run.duration` extends every point. Points are
//! dealt to shards round robin (point i to shard i mod N), so N processes
//! share a scan without talking to each other; `DIR/scan.json` lists the
//! points for [`merge`], which collects them into one table and figures.
//!
//! Bad scan files are bad input like bad scenes: exit status 2, one line
//! naming the key, nothing written. Every point's scene is resolved (and so
//! checked) before the first one runs.

pub mod merge;

use crate::error::{Error, InputError, Result};
use crate::output;
use crate::scene::{self, Override, Scene};
use crate::simulation::{self, CHECKPOINT_FILE, Checkpoint, DONE_FILE, RunOptions};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::time::Duration;

/// The scan file's schema version.
pub const SCAN_VERSION: u32 = 1;

/// Most points a scan may have.
pub const MAX_POINTS: usize = 100_000;

/// Names of the built-in scans.
pub const BUILTIN_NAMES: [&str; 3] = ["paper-force", "size-scan", "density-scan"];

/// File name of the point list a scan writes into its folder.
pub const MANIFEST_FILE: &str = "scan.json";

/// The scene a part of a scan starts from.
#[derive(Debug, Clone, PartialEq)]
pub enum Base {
    /// A built-in scene.
    Preset(String),
    /// A scene file's text, and where it was read (named in errors).
    File {
        /// The file.
        path: PathBuf,
        /// Its text.
        text: String,
    },
}

impl Base {
    fn text_and_origin(&self) -> Result<(String, String)> {
        match self {
            Base::Preset(p) => scene::preset_text(p)
                .map(|t| (t, p.clone()))
                .ok_or_else(|| {
                    Error::input(
                        "preset",
                        format!(
                            "unknown preset `{p}`; known: {}",
                            scene::PRESET_NAMES.join(", ")
                        ),
                    )
                }),
            Base::File { path, text } => Ok((text.clone(), path.display().to_string())),
        }
    }
}

/// One Cartesian product: a base scene, fixed overrides, varied keys.
#[derive(Debug, Clone, PartialEq)]
pub struct Part {
    /// The base scene.
    pub base: Base,
    /// Fixed overrides, in order.
    pub set: Vec<(String, toml::Value)>,
    /// Varied keys with their values, the first varying slowest.
    pub vary: Vec<(String, Vec<toml::Value>)>,
}

/// A scan before its points are resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct ScanSpec {
    /// Name (the built-in's, or the scan file's stem).
    pub name: String,
    /// The products, run one after the other.
    pub parts: Vec<Part>,
}

/// One point of a scan, resolved.
#[derive(Debug, Clone)]
pub struct Point {
    /// Position in the scan, from 0.
    pub index: usize,
    /// Folder name under `points/`.
    pub name: String,
    /// The varied keys' values at this point, in the scan's key order.
    pub values: Vec<(String, toml::Value)>,
    /// The point's scene.
    pub scene: Scene,
}

/// A scan with every point resolved.
#[derive(Debug, Clone)]
pub struct Scan {
    /// Name.
    pub name: String,
    /// Every varied key, in order of first appearance.
    pub varied: Vec<String>,
    /// The points, in scan order.
    pub points: Vec<Point>,
}

/// A share of the points: shard `index` of `count` runs the points whose
/// index is `index` mod `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This shard, from 0.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl Shard {
    /// The whole scan.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// `I/N` with 0 ≤ I < N (bad input naming `key` otherwise).
    pub fn parse(text: &str, key: &str) -> Result<Shard> {
        let bad = || {
            Error::input(
                key,
                format!("expected I/N with 0 ≤ I < N (e.g. 0/4), got `{text}`"),
            )
        };
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let (index, count): (usize, usize) = (
            i.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// The shard of a Slurm job array: `SLURM_ARRAY_TASK_ID` less
    /// `SLURM_ARRAY_TASK_MIN` (0 when unset) of `SLURM_ARRAY_TASK_COUNT`;
    /// `None` outside a job array. `var` reads the environment.
    pub fn from_slurm(var: impl Fn(&str) -> Option<String>) -> Result<Option<Shard>> {
        let Some(id) = var("SLURM_ARRAY_TASK_ID") else {
            return Ok(None);
        };
        let num = |name: &str, v: Option<String>| -> Result<usize> {
            let v = v.ok_or_else(|| {
                Error::input(name, "must be set with SLURM_ARRAY_TASK_ID (a job array)")
            })?;
            v.trim()
                .parse()
                .map_err(|_| Error::input(name, format!("must be a whole number, got `{v}`")))
        };
        let id = num("SLURM_ARRAY_TASK_ID", Some(id))?;
        let count = num("SLURM_ARRAY_TASK_COUNT", var("SLURM_ARRAY_TASK_COUNT"))?;
        let min = match var("SLURM_ARRAY_TASK_MIN") {
            Some(m) => num("SLURM_ARRAY_TASK_MIN", Some(m))?,
            None => 0,
        };
        let index = id.checked_sub(min).filter(|&i| i < count).ok_or_else(|| {
            Error::input(
                "SLURM_ARRAY_TASK_ID",
                format!(
                    "{id} is not in [{min}, {}) (SLURM_ARRAY_TASK_MIN, + SLURM_ARRAY_TASK_COUNT): \
                     use a contiguous array such as --array=0-{}",
                    min + count,
                    count.saturating_sub(1)
                ),
            )
        })?;
        Ok(Some(Shard { index, count }))
    }

    /// Whether point `index` belongs to this shard.
    pub fn owns(&self, index: usize) -> bool {
        index % self.count == self.index
    }
}

/// A value as short text: numbers as Rust prints them (60, 8.5, 0.725),
/// strings bare, anything else as TOML.
pub fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(x) => format!("{x}"),
        toml::Value::Integer(i) => i.to_string(),
        toml::Value::String(s) => s.clone(),
        toml::Value::Boolean(b) => b.to_string(),
        other => other.to_string(),
    }
}

/// A value as JSON (for the point list).
fn value_json(v: &toml::Value) -> serde_json::Value {
    match v {
        toml::Value::Float(x) => serde_json::json!(x),
        toml::Value::Integer(i) => serde_json::json!(i),
        toml::Value::Boolean(b) => serde_json::json!(b),
        other => serde_json::Value::String(value_text(other)),
    }
}

/// Flattens a table of overrides into dotted keys: `"run.duration" = 1`
/// and `[set.run] duration = 1` both give `run.duration`.
fn flatten(prefix: &str, table: &toml::Table, out: &mut Vec<(String, toml::Value)>) {
    for (k, v) in table {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(t) => flatten(&key, t, out),
            other => out.push((key, other.clone())),
        }
    }
}

/// The position in the file text of every leaf of a table (dotted keys),
/// to keep `[vary]` in the order the file writes it.
fn leaf_positions(prefix: &str, table: &toml::de::DeTable<'_>, out: &mut Vec<(String, usize)>) {
    for (k, v) in table {
        let key = if prefix.is_empty() {
            k.get_ref().to_string()
        } else {
            format!("{prefix}.{}", k.get_ref())
        };
        match v.get_ref() {
            toml::de::DeValue::Table(t) => leaf_positions(&key, t, out),
            _ => out.push((key, k.span().start)),
        }
    }
}

/// Parses scan file text; `path` is where it was read (named in errors,
/// and the folder a relative `scene` is read from).
pub fn parse_scan(text: &str, path: &Path) -> Result<ScanSpec> {
    let origin = path.display().to_string();
    let table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
        let at = e
            .span()
            .map(|s| format!(" (line {})", text[..s.start].matches('\n').count() + 1))
            .unwrap_or_default();
        Error::input(
            &origin,
            format!("not valid TOML{at}: {}", e.message().replace('\n', " ")),
        )
    })?;
    for k in table.keys() {
        if !["version", "preset", "scene", "set", "vary"].contains(&k.as_str()) {
            return Err(Error::input(
                k,
                "unknown key in a scan file; known: version, preset, scene, [set], [vary]",
            ));
        }
    }
    match table.get("version") {
        Some(toml::Value::Integer(v)) if *v == SCAN_VERSION as i64 => {}
        Some(v) => {
            return Err(Error::input(
                "version",
                format!("this program reads scan files of version {SCAN_VERSION}, got {v}"),
            ));
        }
        None => {
            return Err(Error::input(
                "version",
                format!("missing; write `version = {SCAN_VERSION}`"),
            ));
        }
    }
    let text_of = |key: &str| match table.get(key) {
        None => Ok(None),
        Some(toml::Value::String(s)) => Ok(Some(s.clone())),
        Some(v) => Err(Error::input(
            key,
            format!("must be a string, got {}", v.type_str()),
        )),
    };
    let base = match (text_of("preset")?, text_of("scene")?) {
        (Some(p), None) => {
            if scene::preset_text(&p).is_none() {
                return Err(Error::input(
                    "preset",
                    format!(
                        "unknown preset `{p}`; known: {}",
                        scene::PRESET_NAMES.join(", ")
                    ),
                ));
            }
            Base::Preset(p)
        }
        (None, Some(f)) => {
            let file = path.parent().unwrap_or(Path::new("")).join(&f);
            let text = std::fs::read_to_string(&file).map_err(|e| {
                Error::input(
                    "scene",
                    format!("cannot read the scene file {}: {e}", file.display()),
                )
            })?;
            Base::File { path: file, text }
        }
        _ => {
            return Err(Error::input(
                "preset",
                "give exactly one of `preset = \"NAME\"` and `scene = \"file.toml\"`",
            ));
        }
    };
    let section = |key: &str| match table.get(key) {
        None => Ok(toml::Table::new()),
        Some(toml::Value::Table(t)) => Ok(t.clone()),
        Some(v) => Err(Error::input(
            key,
            format!("must be a table, got {}", v.type_str()),
        )),
    };
    let mut set = Vec::new();
    flatten("", &section("set")?, &mut set);
    let mut vary_flat = Vec::new();
    flatten("", &section("vary")?, &mut vary_flat);
    // The file's order of the varied keys (the parsed table is sorted).
    let mut positions = Vec::new();
    if let Ok(doc) = toml::de::DeTable::parse(text) {
        let vary = doc.get_ref().iter().find(|(k, _)| k.get_ref() == "vary");
        if let Some(toml::de::DeValue::Table(t)) = vary.map(|v| v.1.get_ref()) {
            leaf_positions("", t, &mut positions);
        }
    }
    let at = |k: &str| {
        positions
            .iter()
            .find(|p| p.0 == k)
            .map_or(usize::MAX, |p| p.1)
    };
    vary_flat.sort_by_key(|(k, _)| at(k));
    let mut vary = Vec::new();
    for (k, v) in vary_flat {
        let key = format!("vary.{k}");
        let toml::Value::Array(values) = v else {
            return Err(Error::input(
                key,
                format!("must be a list of values, got {}", v.type_str()),
            ));
        };
        if values.is_empty() {
            return Err(Error::input(key, "must list at least one value"));
        }
        for (i, x) in values.iter().enumerate() {
            if values[..i].contains(x) {
                return Err(Error::input(key, format!("lists {} twice", value_text(x))));
            }
        }
        if set.iter().any(|(s, _)| s == &k) {
            return Err(Error::input(key, "is also fixed in [set]; remove one"));
        }
        vary.push((k, values));
    }
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "scan".into());
    Ok(ScanSpec {
        name,
        parts: vec![Part { base, set, vary }],
    })
}

/// Loads a scan file (an unreadable file is bad input naming it).
pub fn load_scan(path: &Path) -> Result<ScanSpec> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        Error::input(
            path.display().to_string(),
            format!("cannot read the scan file: {e}"),
        )
    })?;
    parse_scan(&text, path)
}

/// `from`, `from + step`, … up to `to` included (to 10⁻⁹ of a step).
fn range(from: f64, to: f64, step: f64) -> Vec<toml::Value> {
    let n = ((to - from) / step + 1e-9).floor() as usize;
    (0..=n)
        .map(|i| toml::Value::Float(from + step * i as f64))
        .collect()
}

fn floats(x: &[f64]) -> Vec<toml::Value> {
    x.iter().map(|&v| toml::Value::Float(v)).collect()
}

/// A built-in scan, or `None` for an unknown name.
///
/// - `paper-force`: the force against separation of Cattuto et al.'s
///   Fig. 1, R from D + 0.5 to L/2 for L = 60 d (steps of 0.5 d, 44
///   points) and L = 80 d (steps of 0.75 d, 43 points), D = 8 d, the
///   preset's 300 windows of 33.4 t0 per point (lengthen with `--set
///   run.duration=...`);
/// - `size-scan`: the driven bulk (no intruders) for L = 20 … 640 d in
///   steps of √2 (rounded to whole d; 146 to 150 000 grains), for T
///   against L: each box equilibrates for two relaxation times of its
///   slowest shear mode (at least 100 t0) and measures for three (at
///   least 60 windows of 33.4 t0; whole windows), as the scene resolver
///   advises;
/// - `density-scan`: paper-l60 (R = 20 d, L = 60 d) at n = 0.2 … 0.85 d⁻²,
///   densest around the theory's sign change of C (0.727 d⁻² with the
///   elastic kernel, 0.735 with the Enskog one at α = 0.8).
pub fn builtin(name: &str) -> Option<ScanSpec> {
    let preset = |p: &str| Base::Preset(p.into());
    let parts = match name {
        "paper-force" => [(60.0, 0.5), (80.0, 0.75)]
            .iter()
            .map(|&(l, step)| Part {
                base: preset("paper-l60"),
                set: Vec::new(),
                vary: vec![
                    ("box.size".into(), floats(&[l])),
                    ("intruders.separation".into(), range(8.5, l / 2.0, step)),
                ],
            })
            .collect(),
        "size-scan" => SIZES
            .iter()
            .map(|&l| {
                // The slowest shear mode sets how long a box needs (the
                // resolver's rule, crate::scene::EQUILIBRATION_SHEAR_TIMES).
                let shear = size_scan_shear_time(l);
                let eq = (scene::EQUILIBRATION_SHEAR_TIMES * shear).ceil().max(100.0);
                let duration = (scene::DURATION_SHEAR_TIMES * shear / 33.4)
                    .ceil()
                    .max(60.0)
                    * 33.4;
                Part {
                    base: preset("driven-bulk"),
                    set: vec![
                        ("run.duration".into(), toml::Value::Float(duration)),
                        ("run.equilibration".into(), toml::Value::Float(eq)),
                    ],
                    vary: vec![("box.size".into(), floats(&[l]))],
                }
            })
            .collect(),
        "density-scan" => vec![Part {
            base: preset("paper-l60"),
            set: Vec::new(),
            vary: vec![(
                "grains.density".into(),
                floats(&[
                    0.2, 0.3, 0.4, 0.5, 0.6, 0.65, 0.7, 0.725, 0.75, 0.775, 0.8, 0.85,
                ]),
            )],
        }],
        _ => return None,
    };
    Some(ScanSpec {
        name: name.into(),
        parts,
    })
}

/// The box sides (d) of the built-in size scan: steps of √2 from 20 d,
/// rounded to whole d.
pub const SIZES: [f64; 11] = [
    20.0, 28.0, 40.0, 57.0, 80.0, 113.0, 160.0, 226.0, 320.0, 453.0, 640.0,
];

/// The slowest shear mode's relaxation time (t0) of driven-bulk at side
/// `l` (d), as the scene resolver computes it.
fn size_scan_shear_time(l: f64) -> f64 {
    let s = scene::preset(
        "driven-bulk",
        &[format!("box.size={l}").parse().expect("an override")],
    )
    .expect("driven-bulk resolves at every size of the scan");
    s.shear_relaxation / s.units.time
}

/// A folder-name-safe version of a value or key.
fn safe(text: &str) -> String {
    text.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._+-=".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

impl ScanSpec {
    /// Resolves every point with `extra` overrides (the command line's
    /// `--set`, applied after `[set]`; a varied key cannot be set). An
    /// invalid point is bad input naming the scene key and the point.
    pub fn resolve(&self, extra: &[Override]) -> Result<Scan> {
        let mut varied: Vec<String> = Vec::new();
        for p in &self.parts {
            for (k, _) in &p.vary {
                if !varied.contains(k) {
                    varied.push(k.clone());
                }
            }
        }
        for o in extra {
            if varied.contains(&o.key) {
                return Err(Error::input(
                    "--set",
                    format!("{} is varied by the scan and cannot be set", o.key),
                ));
            }
        }
        let total: usize = self
            .parts
            .iter()
            .map(|p| p.vary.iter().map(|v| v.1.len()).product::<usize>())
            .sum();
        if total > MAX_POINTS {
            return Err(Error::input(
                "vary",
                format!("gives {total} points, more than {MAX_POINTS}"),
            ));
        }
        let width = (total.max(1) - 1).to_string().len().max(3);
        let mut points = Vec::with_capacity(total);
        for part in &self.parts {
            let (text, origin) = part.base.text_and_origin()?;
            let n: usize = part.vary.iter().map(|v| v.1.len()).product();
            for j in 0..n {
                // Mixed radix, the last key fastest.
                let mut rest = j;
                let mut values = vec![None; part.vary.len()];
                for (slot, (k, vs)) in values.iter_mut().zip(&part.vary).rev() {
                    *slot = Some((k.clone(), vs[rest % vs.len()].clone()));
                    rest /= vs.len();
                }
                let values: Vec<(String, toml::Value)> = values.into_iter().flatten().collect();
                let index = points.len();
                let mut overrides: Vec<Override> = part
                    .set
                    .iter()
                    .map(|(k, v)| Override {
                        key: k.clone(),
                        value: v.clone(),
                    })
                    .collect();
                overrides.extend_from_slice(extra);
                overrides.extend(values.iter().map(|(k, v)| Override {
                    key: k.clone(),
                    value: v.clone(),
                }));
                let describe = || {
                    values
                        .iter()
                        .map(|(k, v)| format!("{k} = {}", value_text(v)))
                        .collect::<Vec<_>>()
                        .join(", ")
                };
                let scene = scene::parse(&text, &origin, &overrides).map_err(|e| match e {
                    Error::Input(InputError { key, message }) => Error::input(
                        key,
                        format!("{message} (scan point {index}: {})", describe()),
                    ),
                    other => other,
                })?;
                let mut name = format!("{index:0width$}");
                for (k, v) in &values {
                    name.push('-');
                    name.push_str(&safe(&format!("{k}={}", value_text(v))));
                }
                points.push(Point {
                    index,
                    name,
                    values,
                    scene,
                });
            }
        }
        Ok(Scan {
            name: self.name.clone(),
            varied,
            points,
        })
    }
}

/// The point list a scan writes as `scan.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Format version.
    pub version: u32,
    /// The scan's name.
    pub name: String,
    /// The varied keys, in order.
    pub varied: Vec<String>,
    /// The points in scan order.
    pub points: Vec<ManifestPoint>,
}

/// One point of [`Manifest`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ManifestPoint {
    /// Position in the scan.
    pub index: usize,
    /// Folder under `points/`.
    pub name: String,
    /// The varied keys' values (key → value).
    pub values: serde_json::Map<String, serde_json::Value>,
}

impl Scan {
    /// The point list.
    pub fn manifest(&self) -> Manifest {
        Manifest {
            version: SCAN_VERSION,
            name: self.name.clone(),
            varied: self.varied.clone(),
            points: self
                .points
                .iter()
                .map(|p| ManifestPoint {
                    index: p.index,
                    name: p.name.clone(),
                    values: p
                        .values
                        .iter()
                        .map(|(k, v)| (k.clone(), value_json(v)))
                        .collect(),
                })
                .collect(),
        }
    }
}

/// Reads `DIR/scan.json` (bad input naming the folder if it is not a scan's).
pub fn read_manifest(dir: &Path) -> Result<Manifest> {
    let path = dir.join(MANIFEST_FILE);
    let text = std::fs::read_to_string(&path).map_err(|e| {
        Error::input(
            dir.display().to_string(),
            format!("not a scan folder ({MANIFEST_FILE}: {e})"),
        )
    })?;
    serde_json::from_str(&text).map_err(|e| {
        Error::input(
            path.display().to_string(),
            format!("not a scan point list: {e}"),
        )
    })
}

/// The folder of a point.
pub fn point_dir(dir: &Path, name: &str) -> PathBuf {
    dir.join("points").join(name)
}

/// What a point's folder holds against the point's scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PointState {
    /// Finished with this scene: skipped.
    Done,
    /// Finished with a shorter run.duration: extended.
    Extend,
    /// Stopped or killed: resumed from its checkpoint.
    Resume,
    /// Not started (or killed before its first checkpoint).
    Fresh,
}

impl PointState {
    /// A word for the progress lines.
    pub fn word(self) -> &'static str {
        match self {
            PointState::Done => "done",
            PointState::Extend => "extending",
            PointState::Resume => "resuming",
            PointState::Fresh => "starting",
        }
    }
}

/// The state of `point` in `dir`: a finished folder whose scene is this
/// point's is done; a checkpoint must fit the scene (only run.duration may
/// differ, and not below what was measured), else bad input naming the
/// key and the point.
pub fn point_state(dir: &Path, point: &Point) -> Result<PointState> {
    let folder = point_dir(dir, &point.name);
    let text = point.scene.to_toml();
    let done = folder.join(DONE_FILE).is_file();
    if done && std::fs::read_to_string(folder.join("scene.toml")).is_ok_and(|t| t == text) {
        return Ok(PointState::Done);
    }
    match Checkpoint::read(&folder.join(CHECKPOINT_FILE))? {
        Some(c) => {
            c.check_resumes(&point.scene).map_err(|e| match e {
                Error::Input(InputError { key, message }) => Error::input(
                    key,
                    format!(
                        "{message} (scan point {} in {})",
                        point.index,
                        folder.display()
                    ),
                ),
                other => other,
            })?;
            Ok(if done {
                PointState::Extend
            } else {
                PointState::Resume
            })
        }
        None => Ok(PointState::Fresh),
    }
}

/// How to run a scan.
#[derive(Debug, Clone)]
pub struct ScanOptions {
    /// The scan's folder.
    pub dir: PathBuf,
    /// Which points.
    pub shard: Shard,
    /// Run options for each point: its threads, the stop flag, and the
    /// scan's progress display, which every point reports into.
    pub run: RunOptions,
    /// Points run at once.
    pub jobs: usize,
    /// Least wall time between two checkpoints of a point.
    pub checkpoint_every: Duration,
    /// Print a line per point.
    pub verbose: bool,
}

/// Points a scan runs at once by default on `threads` threads: one per
/// thread, or fewer when a point's replicas can use several (the largest
/// number of replicas of any point, up to `threads`, share one point).
pub fn default_jobs(scan: &Scan, threads: usize) -> usize {
    let widest = scan
        .points
        .iter()
        .map(|p| p.scene.replicas as usize)
        .max()
        .unwrap_or(1)
        .clamp(1, threads.max(1));
    (threads / widest).max(1)
}

/// What a scan run did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ScanReport {
    /// Points of this shard.
    pub owned: usize,
    /// Points found finished and skipped.
    pub skipped: usize,
    /// Points run to completion now.
    pub finished: usize,
    /// Whether a stop request ended the scan early.
    pub stopped: bool,
}

/// Checks that `dir` can hold `scan` (no other scan's point list) and every
/// point of `shard` its folder; returns each owned point's state. Writes
/// nothing.
pub fn prepare(scan: &Scan, dir: &Path, shard: Shard) -> Result<Vec<(usize, PointState)>> {
    if dir.join(MANIFEST_FILE).exists() {
        let old = read_manifest(dir)?;
        let new = scan.manifest();
        if old.points != new.points || old.varied != new.varied {
            return Err(Error::input(
                "--out",
                format!(
                    "{} holds another scan ({}, {} points): use another folder",
                    dir.display(),
                    old.name,
                    old.points.len()
                ),
            ));
        }
    } else if dir.exists() && !holds_only_scan_leftovers(dir) {
        return Err(Error::input(
            "--out",
            format!(
                "{} exists and is not a scan folder: use a new or empty folder",
                dir.display()
            ),
        ));
    }
    scan.points
        .iter()
        .filter(|p| shard.owns(p.index))
        .map(|p| Ok((p.index, point_state(dir, p)?)))
        .collect()
}

/// Whether `dir` is empty but for what a scan starting in it at the same
/// moment (another shard) may have written already: `points/` and
/// temporary files.
fn holds_only_scan_leftovers(dir: &Path) -> bool {
    std::fs::read_dir(dir).is_ok_and(|d| {
        d.flatten().all(|e| {
            let n = e.file_name().to_string_lossy().into_owned();
            n == "points" || n.starts_with('.')
        })
    })
}

/// Runs this shard's unfinished points of `scan`, `opts.jobs` at a time in
/// scan order (see the module notes); stops at a stop request, leaving the
/// points that were running resumable. A point that fails stops the
/// others at their next interval boundary; its error is returned.
pub fn run(scan: &Scan, opts: &ScanOptions) -> Result<ScanReport> {
    let states = prepare(scan, &opts.dir, opts.shard)?;
    output::io(&opts.dir, std::fs::create_dir_all(&opts.dir))?;
    let json = serde_json::to_string_pretty(&scan.manifest()).expect("a manifest serialises");
    output::write_atomic(&opts.dir.join(MANIFEST_FILE), (json + "\n").as_bytes())?;
    output::io(&opts.dir, std::fs::create_dir_all(opts.dir.join("points")))?;
    let stop = opts.run.stop.clone().unwrap_or_default();
    let run = RunOptions {
        stop: Some(stop.clone()),
        ..opts.run.clone()
    };
    let progress = run.progress.clone().unwrap_or_default();
    let mut pending: Vec<(usize, usize, PointState)> = Vec::new();
    for (k, &(index, state)) in states.iter().enumerate() {
        if state == PointState::Done {
            progress.add(scan.points[index].scene.planned_t0(), 0);
        } else {
            pending.push((k, index, state));
        }
    }
    let skipped = states.len() - pending.len();
    let finished = std::sync::atomic::AtomicUsize::new(0);
    let note = |running: usize| {
        progress.set_note(format!(
            "  points: {} of {} done, {running} running",
            skipped + finished.load(Ordering::Relaxed),
            states.len()
        ));
    };
    let running = std::sync::atomic::AtomicUsize::new(0);
    note(0);
    let mut outcomes: Vec<Option<bool>> = vec![None; pending.len()];
    let result = crate::parallel::for_each(opts.jobs, &mut outcomes, |j, outcome| {
        let (k, index, state) = pending[j];
        if stop.load(Ordering::Relaxed) {
            return Ok(());
        }
        let point = &scan.points[index];
        let folder = point_dir(&opts.dir, &point.name);
        if opts.verbose {
            progress.println(&format!(
                "[{}/{}] point {}: {} ({} grains × {} replicas, {} engine, {} t0)",
                k + 1,
                states.len(),
                point.name,
                state.word(),
                point.scene.grains,
                point.scene.replicas,
                point.scene.engine.name(),
                point.scene.duration / point.scene.units.time
            ));
        }
        if opts.verbose {
            for line in &point.scene.advice {
                progress.println(&format!("      note: {line}"));
            }
        }
        note(running.fetch_add(1, Ordering::Relaxed) + 1);
        let done =
            simulation::run_in_folder(&point.scene, &folder, &run, opts.checkpoint_every, true);
        let (out, summary) = match done {
            Ok(d) => d,
            Err(e) => {
                // The others stop at their next boundary, resumable.
                stop.store(true, Ordering::Relaxed);
                return Err(e);
            }
        };
        *outcome = Some(out.complete);
        if out.complete {
            finished.fetch_add(1, Ordering::Relaxed);
        }
        note(running.fetch_sub(1, Ordering::Relaxed) - 1);
        if opts.verbose {
            let force = summary
                .force
                .as_ref()
                .map(|f| {
                    format!(
                        ", F·D/{} = {:+.4} ± {:.4}",
                        f.reduced_by, f.mean_reduced, f.stderr_reduced
                    )
                })
                .unwrap_or_default();
            progress.println(&format!(
                "      point {}: T = {:.5} ± {:.5} e0{force}, {:.1} s wall{}",
                point.name,
                summary.temperature,
                summary.temperature_stderr,
                summary.wall_seconds,
                if out.complete { "" } else { " (stopped)" }
            ));
        }
        Ok(())
    });
    result?;
    let finished = outcomes.iter().filter(|o| **o == Some(true)).count();
    Ok(ScanReport {
        owned: states.len(),
        skipped,
        finished,
        stopped: finished < pending.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(text: &str) -> Result<ScanSpec> {
        parse_scan(text, Path::new("test.toml"))
    }

    /// The README's example: 3 separations × 2 seeds, the seed fastest, in
    /// the file's key order (which is not alphabetical here).
    #[test]
    fn cartesian_product_follows_the_file_order() {
        let s = spec(
            "version = 1\npreset = \"paper-l60\"\n[set]\n\"run.duration\" = 40.0\n[vary]\n\
             \"run.seed\" = [1, 2]\n\"intruders.separation\" = [12.0, 16.0, 20.0]\n",
        )
        .unwrap()
        .resolve(&[])
        .unwrap();
        assert_eq!(s.varied, ["run.seed", "intruders.separation"]);
        let seeds: Vec<u64> = s.points.iter().map(|p| p.scene.seed).collect();
        assert_eq!(seeds, [1, 1, 1, 2, 2, 2]);
        let r: Vec<f64> = s
            .points
            .iter()
            .map(|p| p.scene.intruders[1].x - p.scene.intruders[0].x)
            .collect();
        assert_eq!(r, [12.0, 16.0, 20.0, 12.0, 16.0, 20.0]);
        assert_eq!(s.points[4].name, "004-run.seed=2-intruders.separation=16");
        assert!(s.points.iter().all(|p| p.scene.duration == 40.0));
    }

    #[test]
    fn shards_split_the_points_round_robin() {
        let shards: Vec<Shard> = (0..3)
            .map(|i| Shard::parse(&format!("{i}/3"), "--shard").unwrap())
            .collect();
        for i in 0..10 {
            assert_eq!(shards.iter().filter(|s| s.owns(i)).count(), 1);
        }
        for bad in ["3/3", "1", "a/2", "0/0", "-1/2"] {
            assert!(Shard::parse(bad, "--shard").is_err(), "{bad}");
        }
        let env = |id: &'static str, count: &'static str, min: Option<&'static str>| {
            move |k: &str| match k {
                "SLURM_ARRAY_TASK_ID" => Some(id.to_string()),
                "SLURM_ARRAY_TASK_COUNT" => Some(count.to_string()),
                "SLURM_ARRAY_TASK_MIN" => min.map(str::to_string),
                _ => None,
            }
        };
        let s = Shard::from_slurm(env("5", "4", Some("3")))
            .unwrap()
            .unwrap();
        assert_eq!(s, Shard { index: 2, count: 4 });
        assert!(Shard::from_slurm(env("7", "4", Some("3"))).is_err());
        assert_eq!(Shard::from_slurm(|_| None).unwrap(), None);
    }

    #[test]
    fn builtin_scans_resolve() {
        let counts: Vec<usize> = BUILTIN_NAMES
            .iter()
            .map(|n| builtin(n).unwrap().resolve(&[]).unwrap().points.len())
            .collect();
        assert_eq!(counts, [87, 11, 12]);
        let p = builtin("paper-force").unwrap().resolve(&[]).unwrap();
        let last60 = &p.points[43].scene;
        assert_eq!(
            (last60.lx, last60.intruders[1].x - last60.intruders[0].x),
            (60.0, 30.0)
        );
        let last = &p.points[86].scene;
        assert_eq!(
            (last.lx, last.intruders[1].x - last.intruders[0].x),
            (80.0, 40.0)
        );
    }
}
