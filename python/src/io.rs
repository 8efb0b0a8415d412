//! Reading what runs and scans wrote: the snapshot frames (the library's
//! own extended-XYZ reader) and a scan's merged table.

use crate::to_py;
use casimir::output::extxyz::{FrameReader, Kind};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use std::io::BufReader;
use std::path::PathBuf;
use std::sync::Mutex;

/// One frame as arrays: measured time (t0), box (Lx, Ly) (d), positions
/// (N, 2) (d), velocities (N, 2) (√(e0/m)), radii (N,) (d) and which
/// particles are intruders (N,).
type FrameArrays<'py> = (
    f64,
    (f64, f64),
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
);

/// The frames of a snapshot file (extended XYZ), one at a time.
#[pyclass(frozen, module = "casimir")]
pub struct SnapshotReader {
    reader: Mutex<FrameReader<BufReader<std::fs::File>>>,
}

#[pymethods]
impl SnapshotReader {
    /// Opens `path` (a `snapshots.extxyz`); a missing or unreadable file
    /// raises `SceneError` naming it.
    #[new]
    fn new(path: PathBuf) -> PyResult<Self> {
        Ok(SnapshotReader {
            reader: Mutex::new(FrameReader::open(&path).map_err(to_py)?),
        })
    }

    fn __iter__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }

    /// The next frame as (time, box, positions, velocities, radius,
    /// intruder), or StopIteration at the end of the file.
    fn __next__<'py>(&self, py: Python<'py>) -> PyResult<Option<FrameArrays<'py>>> {
        let frame = py
            .detach(|| {
                self.reader
                    .lock()
                    .expect("no panic holds the reader")
                    .next_frame()
            })
            .map_err(to_py)?;
        let Some(f) = frame else {
            return Ok(None);
        };
        let n = f.particles.len();
        let flat = |get: fn(&casimir::output::extxyz::Particle) -> [f64; 2]| {
            let v: Vec<f64> = f.particles.iter().flat_map(get).collect();
            Array2::from_shape_vec((n, 2), v).expect("two columns per particle")
        };
        let pos = flat(|p| p.pos).into_pyarray(py);
        let vel = flat(|p| p.vel).into_pyarray(py);
        let radius: Vec<f64> = f.particles.iter().map(|p| p.radius).collect();
        let intruder: Vec<bool> = f
            .particles
            .iter()
            .map(|p| p.kind == Kind::Intruder)
            .collect();
        Ok(Some((
            f.time,
            (f.size[0], f.size[1]),
            pos,
            vel,
            PyArray1::from_vec(py, radius),
            PyArray1::from_vec(py, intruder),
        )))
    }
}

/// Merges the scan in `folder` as `casimir merge FOLDER --out CSV` does,
/// writing the table to `csv` (its figures beside it) and nothing into the
/// scan's folder; returns `csv`.
#[pyfunction]
pub fn merge_scan(py: Python<'_>, folder: PathBuf, csv: PathBuf) -> PyResult<PathBuf> {
    py.detach(|| casimir::scan::merge::merge(&folder, Some(&csv), None))
        .map_err(to_py)?;
    Ok(csv)
}
