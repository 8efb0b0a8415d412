//! Snapshots: `run.snapshots.every` writes extended XYZ frames that a
//! parser written here from the format's rules (not the program's reader)
//! reads back, every field checked against the scene and the engine; both
//! engines write the same format.
//!
//! The extended XYZ rules followed (as OVITO and ASE read them): a frame is
//! a line with the number of particles N, a comment line of `key=value`
//! pairs separated by whitespace, where a value holding spaces is enclosed
//! in double quotes, then N lines of whitespace-separated columns. The
//! `Properties` value lists the columns as `name:type:count` triples,
//! type S (string), R (real), I (integer) or L (logical, T or F);
//! `Lattice` holds the three cell vectors' nine components, vector by
//! vector; `pbc` the periodicity of each axis as T or F.

mod common;

use casimir::engine::Engine;
use casimir::simulation::{self, Persistence, RunOptions};
use std::collections::BTreeMap;
use std::path::Path;

/// One column value, typed as `Properties` says.
#[derive(Debug, Clone, PartialEq)]
enum Value {
    S(String),
    R(f64),
    I(i64),
    L(bool),
}

/// A frame: its comment-line pairs and, per particle, each property's values.
#[derive(Debug)]
struct XyzFrame {
    info: BTreeMap<String, String>,
    /// (name, type, count) in order.
    properties: Vec<(String, char, usize)>,
    rows: Vec<BTreeMap<String, Vec<Value>>>,
}

/// Splits a comment line into key=value pairs, honouring double quotes.
fn pairs(line: &str) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    let chars: Vec<char> = line.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        while i < chars.len() && chars[i].is_whitespace() {
            i += 1;
        }
        if i >= chars.len() {
            break;
        }
        let start = i;
        while chars[i] != '=' {
            i += 1;
        }
        let key: String = chars[start..i].iter().collect();
        i += 1;
        let value: String = if chars[i] == '"' {
            i += 1;
            let s = i;
            while chars[i] != '"' {
                i += 1;
            }
            let v = chars[s..i].iter().collect();
            i += 1;
            v
        } else {
            let s = i;
            while i < chars.len() && !chars[i].is_whitespace() {
                i += 1;
            }
            chars[s..i].iter().collect()
        };
        assert!(out.insert(key.clone(), value).is_none(), "key {key} twice");
    }
    out
}

/// Parses every frame of an extended XYZ text.
fn parse(text: &str) -> Vec<XyzFrame> {
    let mut lines = text.lines();
    let mut frames = Vec::new();
    while let Some(count) = lines.next() {
        let n: usize = count.trim().parse().expect("a particle count line");
        let info = pairs(lines.next().expect("a comment line"));
        let spec: Vec<&str> = info["Properties"].split(':').collect();
        assert_eq!(spec.len() % 3, 0, "Properties in triples");
        let properties: Vec<(String, char, usize)> = spec
            .chunks(3)
            .map(|t| {
                let ty = t[1].chars().next().unwrap();
                assert!("SRIL".contains(ty) && t[1].len() == 1, "type {}", t[1]);
                (t[0].to_string(), ty, t[2].parse().unwrap())
            })
            .collect();
        let mut rows = Vec::with_capacity(n);
        for _ in 0..n {
            let cols: Vec<&str> = lines
                .next()
                .expect("a particle line")
                .split_whitespace()
                .collect();
            let width: usize = properties.iter().map(|p| p.2).sum();
            assert_eq!(cols.len(), width, "columns of a particle line");
            let mut at = 0;
            let mut row = BTreeMap::new();
            for (name, ty, count) in &properties {
                let vals = cols[at..at + count]
                    .iter()
                    .map(|c| match ty {
                        'S' => Value::S(c.to_string()),
                        'R' => Value::R(c.parse().expect("a real")),
                        'I' => Value::I(c.parse().expect("an integer")),
                        _ => Value::L(match *c {
                            "T" => true,
                            "F" => false,
                            _ => panic!("a logical: {c}"),
                        }),
                    })
                    .collect();
                row.insert(name.clone(), vals);
                at += count;
            }
            rows.push(row);
        }
        frames.push(XyzFrame {
            info,
            properties,
            rows,
        });
    }
    frames
}

fn reals(v: &[Value]) -> Vec<f64> {
    v.iter()
        .map(|x| match x {
            Value::R(r) => *r,
            other => panic!("not a real: {other:?}"),
        })
        .collect()
}

fn word(v: &[Value]) -> &str {
    match &v[0] {
        Value::S(s) => s,
        other => panic!("not a string: {other:?}"),
    }
}

/// Checks the frame's header, the intruders' lines and each grain's
/// radius, kind and position in the box; returns the grains' (x, y, vx, vy).
fn check_frame(f: &XyzFrame, scene: &casimir::scene::Scene, engine: &str) -> Vec<[f64; 4]> {
    let n = scene.grains + scene.intruders.len();
    assert_eq!(f.rows.len(), n);
    let (lx, ly) = (scene.lx, scene.ly);
    let lattice: Vec<f64> = f.info["Lattice"]
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!(lattice, vec![lx, 0.0, 0.0, 0.0, ly, 0.0, 0.0, 0.0, 1.0]);
    assert_eq!(f.info["pbc"], "T T F");
    let names: Vec<(&str, char, usize)> = f
        .properties
        .iter()
        .map(|p| (p.0.as_str(), p.1, p.2))
        .collect();
    assert_eq!(
        names,
        vec![
            ("species", 'S', 1),
            ("pos", 'R', 3),
            ("velo", 'R', 3),
            ("radius", 'R', 1),
            ("kind", 'S', 1)
        ]
    );
    assert_eq!(f.info["engine"], engine);
    assert_eq!(f.info["replica"], "0");
    assert_eq!(f.info["grains"], scene.grains.to_string());
    assert_eq!(f.info["intruders"], scene.intruders.len().to_string());
    assert_eq!(f.info["time_unit"], "t0");
    assert_eq!(f.info["length_unit"], "d");
    assert_eq!(f.info["velocity_unit"], "sqrt(e0/m)");
    let mut grains = Vec::new();
    for (k, row) in f.rows.iter().enumerate() {
        let pos = reals(&row["pos"]);
        let vel = reals(&row["velo"]);
        let radius = reals(&row["radius"])[0];
        assert_eq!((pos[2], vel[2]), (0.0, 0.0), "z components");
        if k < scene.grains {
            assert_eq!(word(&row["kind"]), "grain");
            assert_eq!(word(&row["species"]), "Ar");
            assert_eq!(radius, 0.5);
            assert!(
                (0.0..lx).contains(&pos[0]) && (0.0..ly).contains(&pos[1]),
                "{pos:?}"
            );
            grains.push([pos[0], pos[1], vel[0], vel[1]]);
        } else {
            let i = &scene.intruders[k - scene.grains];
            assert_eq!(word(&row["kind"]), "intruder");
            assert_eq!(word(&row["species"]), "Xe");
            assert_eq!(radius, 0.5 * i.diameter);
            assert_eq!((pos[0], pos[1], vel[0], vel[1]), (i.x, i.y, 0.0, 0.0));
        }
    }
    grains
}

/// Sorted by position, for comparing configurations whose grain order may
/// differ (the event engine re-sorts its grains by cell at checkpoints).
fn sorted(mut g: Vec<[f64; 4]>) -> Vec<[f64; 4]> {
    g.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    g
}

/// paper-l60 with Γ = 8 (so that t0 = 1/2 and √(e0/m) = 2 internal units:
/// the unit conversions are exercised), 6 t0 in windows of 2 t0 cut in
/// intervals of 1 t0, snapshots every 2 t0: three frames at t = 2, 4, 6 t0.
/// The last frame is the engine's configuration at the end of the run:
/// positions (d) to 10⁻⁹ d (the end's checkpoint moves every grain to the
/// current time, which rounds positions by 10⁻¹⁴ d) and velocities in
/// √(e0/m) to 10⁻¹⁴ (the rounding of the unit conversion).
#[test]
fn event_engine_snapshots_read_back_field_by_field() {
    let scene = common::preset(
        "paper-l60",
        &[
            "bath.gamma=8",
            "run.equilibration=1",
            "run.duration=6",
            "run.window=2",
            "run.snapshots.every=2",
        ],
    );
    let tmp = tempfile::tempdir().unwrap();
    let mut engine = common::engine(&scene);
    let persist = Persistence {
        dir: tmp.path().to_path_buf(),
        checkpoint_every: std::time::Duration::ZERO,
    };
    let out = simulation::run_with(
        &scene,
        engine.as_mut(),
        &RunOptions::default(),
        Some(&persist),
        None,
    )
    .unwrap();
    assert_eq!(out.samplers.snapshot_frames, 3);
    let text = std::fs::read_to_string(tmp.path().join("snapshots.extxyz")).unwrap();
    assert_eq!(out.samplers.snapshot_bytes, text.len() as u64);
    let frames = parse(&text);
    assert_eq!(frames.len(), 3);
    let mut last = Vec::new();
    for (k, f) in frames.iter().enumerate() {
        assert_eq!(f.info["frame"], k.to_string());
        let t: f64 = f.info["Time"].parse().unwrap();
        assert!((t - 2.0 * (k + 1) as f64).abs() < 1e-12, "Time {t}");
        last = check_frame(f, &scene, "event");
    }
    let speed = 2.0;
    let pos = engine.positions().remove(0);
    let vel = engine.velocities().remove(0);
    let now: Vec<[f64; 4]> = pos
        .iter()
        .zip(&vel)
        .map(|(p, v)| [p.x, p.y, v.x / speed, v.y / speed])
        .collect();
    let (a, b) = (sorted(last), sorted(now));
    for (x, y) in a.iter().zip(&b) {
        assert!(
            (x[0] - y[0]).abs() < 1e-9 && (x[1] - y[1]).abs() < 1e-9,
            "{x:?} {y:?}"
        );
        // √(e0/m) = Γ^(1/3) = 2 to the rounding of 8^(2/3) in the units.
        assert!(
            (x[2] - y[2]).abs() <= 1e-14 * y[2].abs() && (x[3] - y[3]).abs() <= 1e-14 * y[3].abs()
        );
    }
    // The kinetic temperature of the frame is the engine's (e0 = 4 internal
    // units at Γ = 8): ½ Σ v² / N with v in √(e0/m).
    let ke: f64 = a.iter().map(|g| 0.5 * (g[2] * g[2] + g[3] * g[3])).sum();
    let engine_ke = engine.kinetic_energy()[0] / 4.0;
    assert!((ke / engine_ke - 1.0).abs() < 1e-12);
}

/// The GPU engine writes the same format (engine = gpu) from `casimir run`;
/// its last frame is the engine state read back after the run (f32 values
/// written in full, so equal exactly).
#[test]
fn gpu_engine_writes_the_same_format() {
    let Some(ctx) = common::gpu::device() else {
        return;
    };
    let scene = common::gpu::driven(
        24.0,
        0.3,
        0.8,
        true,
        &["run.duration=2", "run.window=1", "run.snapshots.every=1"],
    );
    let tmp = tempfile::tempdir().unwrap();
    let mut engine = common::gpu::engine(&ctx, &scene);
    let persist = Persistence {
        dir: tmp.path().to_path_buf(),
        checkpoint_every: std::time::Duration::ZERO,
    };
    let out = simulation::run_with(
        &scene,
        &mut engine,
        &RunOptions::default(),
        Some(&persist),
        None,
    )
    .unwrap();
    assert_eq!(out.samplers.snapshot_frames, 2);
    let frames = parse(&std::fs::read_to_string(tmp.path().join("snapshots.extxyz")).unwrap());
    assert_eq!(frames.len(), 2);
    let mut last = Vec::new();
    for f in &frames {
        last = check_frame(f, &scene, "gpu");
    }
    let pos = engine.positions().remove(0);
    let vel = engine.velocities().remove(0);
    for (g, (p, v)) in last.iter().zip(pos.iter().zip(&vel)) {
        assert_eq!(*g, [p.x, p.y, v.x, v.y]);
    }
}

/// The program's own reader (used by `casimir render`) reads what the
/// writer wrote: the independent parser above and it agree.
#[test]
fn the_renderers_reader_agrees_with_the_independent_parser() {
    let scene = common::preset(
        "paper-l60",
        &[
            "run.equilibration=0",
            "run.duration=2",
            "run.window=1",
            "run.snapshots.every=1",
        ],
    );
    let tmp = tempfile::tempdir().unwrap();
    let opts = RunOptions::default();
    simulation::run_in_folder(&scene, tmp.path(), &opts, std::time::Duration::ZERO, false).unwrap();
    let path = tmp.path().join("snapshots.extxyz");
    let ours = parse(&std::fs::read_to_string(&path).unwrap());
    let mut r = casimir::output::extxyz::FrameReader::open(Path::new(&path)).unwrap();
    for f in &ours {
        let g = r.next_frame().unwrap().unwrap();
        assert_eq!(g.time, f.info["Time"].parse::<f64>().unwrap());
        assert_eq!(g.particles.len(), f.rows.len());
        for (p, row) in g.particles.iter().zip(&f.rows) {
            let pos = reals(&row["pos"]);
            let vel = reals(&row["velo"]);
            assert_eq!((p.pos, p.vel), ([pos[0], pos[1]], [vel[0], vel[1]]));
            assert_eq!(p.kind.name(), word(&row["kind"]));
        }
    }
    assert!(r.next_frame().unwrap().is_none());
}
