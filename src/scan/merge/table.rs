//! The merged table: one row per point in scan order, its columns one list
//! of names and the values they take from a point's results.

use super::Row;
use super::read::Measured;
use crate::error::Result;
use crate::output::{csv_bytes, csv_err};
use crate::scan::Manifest;
use std::path::Path;

fn opt(x: Option<f64>) -> String {
    x.map_or(String::new(), |v| v.to_string())
}

/// A column of the merged table after the varied keys and the status: its
/// name (with its unit) and its value for a finished point.
type Column = (&'static str, fn(&Measured) -> String);

/// The columns, in order.
const COLUMNS: [Column; 28] = [
    ("engine", |m| m.summary.engine.clone()),
    ("lx_d", |m| m.summary.box_[0].to_string()),
    ("ly_d", |m| m.summary.box_[1].to_string()),
    ("density_per_d2", |m| m.summary.density.to_string()),
    ("restitution", |m| m.summary.restitution.to_string()),
    ("separation_d", |m| opt(m.separation)),
    ("diameter_d", |m| opt(m.diameter)),
    ("f_d_over_t0", |m| opt(m.reduced_t0().map(|f| f.0))),
    ("f_d_over_t0_stderr", |m| opt(m.reduced_t0().map(|f| f.1))),
    ("f_stderr_reliable", |m| {
        m.force()
            .map_or(String::new(), |f| f.stderr_reliable.to_string())
    }),
    ("theory_f_d_over_t0_full", |m| opt(m.theory.map(|t| t.full))),
    ("theory_f_d_over_t0_k2", |m| opt(m.theory.map(|t| t.k2))),
    ("theory_f_d_over_t0_full_enskog", |m| {
        opt(m.theory.map(|t| t.full_enskog))
    }),
    ("theory_f_d_over_t0_k2_enskog", |m| {
        opt(m.theory.map(|t| t.k2_enskog))
    }),
    ("f_e0_per_d", |m| opt(m.force().map(|f| f.mean))),
    ("f_stderr_e0_per_d", |m| opt(m.force().map(|f| f.stderr))),
    ("sigma_f_e0_per_d", |m| opt(m.force().map(|f| f.std))),
    ("f_d_over_t", |m| opt(m.reduced_t().map(|f| f.0))),
    ("f_d_over_t_stderr", |m| opt(m.reduced_t().map(|f| f.1))),
    ("temperature_e0", |m| m.summary.temperature.to_string()),
    ("temperature_stderr_e0", |m| {
        m.summary.temperature_stderr.to_string()
    }),
    ("temperature_mean_field_e0", |m| {
        opt(m.summary.temperature_mean_field)
    }),
    ("drift_energy_e0", |m| m.summary.drift_energy.to_string()),
    ("collision_frequency_per_t0", |m| {
        m.summary.collision_frequency.to_string()
    }),
    ("pressure_e0_per_d2", |m| m.summary.pressure.to_string()),
    ("windows", |m| {
        m.force().map_or(String::new(), |f| f.windows.to_string())
    }),
    ("duration_t0", |m| m.summary.duration.to_string()),
    ("wall_seconds", |m| m.summary.wall_seconds.to_string()),
];

/// The merged table as CSV bytes.
pub(super) fn table(manifest: &Manifest, rows: &[Row], path: &Path) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header: Vec<String> = vec!["index".into(), "point".into()];
    header.extend(manifest.varied.iter().cloned());
    header.push("status".into());
    header.extend(COLUMNS.iter().map(|c| c.0.to_string()));
    w.write_record(&header).map_err(|e| csv_err(path, e))?;
    for r in rows {
        let mut rec = vec![r.index.to_string(), r.name.clone()];
        rec.extend(r.values.iter().cloned());
        rec.push(r.status.word().into());
        match &r.measured {
            None => rec.extend(std::iter::repeat_n(String::new(), COLUMNS.len())),
            Some(m) => rec.extend(COLUMNS.iter().map(|c| (c.1)(m))),
        }
        w.write_record(&rec).map_err(|e| csv_err(path, e))?;
    }
    csv_bytes(path, w)
}
