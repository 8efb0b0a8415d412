//! The built-in scans: the paper's force curves, the size scan and the
//! density scan.

use super::{Base, Product, ScanSpec};
use crate::scene;

/// Names of the built-in scans.
pub const BUILTIN_NAMES: [&str; 3] = ["paper-force", "size-scan", "density-scan"];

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
            .map(|&(l, step)| Product {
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
                Product {
                    base: preset("driven-bulk"),
                    set: vec![
                        ("run.duration".into(), toml::Value::Float(duration)),
                        ("run.equilibration".into(), toml::Value::Float(eq)),
                    ],
                    vary: vec![("box.size".into(), floats(&[l]))],
                }
            })
            .collect(),
        "density-scan" => vec![Product {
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
