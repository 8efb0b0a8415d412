//! `casimir.Scene`: a validated scene, made and changed by the same
//! functions as the command line's `--preset`, `SCENE.toml` and `--set`.

use crate::{input_error, to_py};
use casimir::scene::{self, Override, PRESET_NAMES};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyList, PyString, PyTuple};
use std::path::PathBuf;

/// A validated scene with every default filled in.
///
/// Make one with `Scene.preset(name)`, `Scene.from_file(path)` or
/// `Scene.from_toml(text)`; `scene.set(key, value)` returns a new scene with
/// one more override (the keys and rules of the command line's
/// `--set key=value`). Scenes are immutable. Units: lengths in d (grain
/// diameter), times in t0, energies in e0 (docs/model.md). Bad input raises
/// `casimir.SceneError` naming the key.
#[pyclass(frozen, module = "casimir", name = "Scene")]
pub struct Scene {
    pub(crate) inner: scene::Scene,
    pub(crate) name: String,
}

/// A Python value as a TOML value for `key`: bool, int, float, list,
/// tuple and dict convert as such; a string is read as the text after
/// `=` of `--set key=value` (a TOML literal if it is one, else the bare
/// word as a string).
fn toml_value(key: &str, value: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    use toml::Value;
    if let Ok(s) = value.cast::<PyString>() {
        let text = s.to_str()?;
        let o: Override = format!("{key}={text}").parse().map_err(to_py)?;
        return Ok(o.value);
    }
    if value.is_instance_of::<PyBool>() {
        return Ok(Value::Boolean(value.extract()?));
    }
    if !value.is_instance_of::<PyFloat>()
        && let Ok(i) = value.extract::<i64>()
    {
        return Ok(Value::Integer(i));
    }
    if let Ok(x) = value.extract::<f64>() {
        return Ok(Value::Float(x));
    }
    if let Ok(d) = value.cast::<PyDict>() {
        let mut table = toml::Table::new();
        for (k, v) in d.iter() {
            let k: String = k
                .extract()
                .map_err(|_| input_error(key, "a table's keys must be strings".to_string()))?;
            let item = toml_value(&format!("{key}.{k}"), &v)?;
            table.insert(k, item);
        }
        return Ok(Value::Table(table));
    }
    if value.is_instance_of::<PyList>() || value.is_instance_of::<PyTuple>() {
        let items = value
            .try_iter()?
            .map(|v| toml_value(key, &v?))
            .collect::<PyResult<Vec<_>>>()?;
        return Ok(Value::Array(items));
    }
    let type_name = value.get_type().name()?.to_string();
    Err(input_error(
        key,
        format!(
            "a `{type_name}` is not a scene value: give a bool, int, float, string, list or dict"
        ),
    ))
}

/// One override `key = value` (the key checked as `--set` checks it).
fn make_override(key: &str, value: &Bound<'_, PyAny>) -> PyResult<Override> {
    let mut o: Override = format!("{key}=0").parse().map_err(to_py)?;
    o.value = toml_value(key, value)?;
    Ok(o)
}

/// Overrides from a mapping `{key: value}` or an iterable of
/// `"key=value"` strings (or `None`: none).
fn overrides_of(overrides: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<Override>> {
    let Some(obj) = overrides else {
        return Ok(Vec::new());
    };
    if obj.is_none() {
        return Ok(Vec::new());
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        return d
            .iter()
            .map(|(k, v)| {
                let k: String = k
                    .extract()
                    .map_err(|_| input_error("--set", "override keys must be strings"))?;
                make_override(&k, &v)
            })
            .collect();
    }
    if obj.is_instance_of::<PyString>() {
        let s: String = obj.extract()?;
        return Ok(vec![s.parse().map_err(to_py)?]);
    }
    obj.try_iter()
        .map_err(|_| {
            input_error(
                "--set",
                "overrides must be a dict {key: value} or a list of \"key=value\" strings",
            )
        })?
        .map(|item| {
            let item = item?;
            let s: String = item.extract().map_err(|_| {
                input_error(
                    "--set",
                    "overrides must be a dict {key: value} or a list of \"key=value\" strings",
                )
            })?;
            s.parse::<Override>().map_err(to_py)
        })
        .collect()
}

impl Scene {
    fn new(inner: scene::Scene, name: String) -> Self {
        Scene { inner, name }
    }

    fn t0(&self, internal: f64) -> f64 {
        internal / self.inner.units.time
    }
}

#[pymethods]
impl Scene {
    /// A built-in scene (`casimir scene --list`: paper-l60, paper-l80,
    /// driven-bulk, elastic-disks), with optional overrides: a dict
    /// `{key: value}` or a list of `"key=value"` strings, applied together
    /// as repeated `--set` flags are.
    #[staticmethod]
    #[pyo3(signature = (name, overrides = None))]
    fn preset(name: &str, overrides: Option<&Bound<'_, PyAny>>) -> PyResult<Scene> {
        let o = overrides_of(overrides)?;
        let s = scene::preset(name, &o).map_err(to_py)?;
        Ok(Scene::new(s, name.to_string()))
    }

    /// A scene file (TOML, `version = 1`), with optional overrides as for
    /// `Scene.preset`.
    #[staticmethod]
    #[pyo3(signature = (path, overrides = None))]
    fn from_file(path: PathBuf, overrides: Option<&Bound<'_, PyAny>>) -> PyResult<Scene> {
        let o = overrides_of(overrides)?;
        let s = scene::load(&path, &o).map_err(to_py)?;
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scene".into());
        Ok(Scene::new(s, name))
    }

    /// A scene from TOML text (`version = 1`); `name` names it in errors
    /// and in `repr`. Overrides as for `Scene.preset`.
    #[staticmethod]
    #[pyo3(signature = (text, overrides = None, name = "scene"))]
    fn from_toml(text: &str, overrides: Option<&Bound<'_, PyAny>>, name: &str) -> PyResult<Scene> {
        let o = overrides_of(overrides)?;
        let s = scene::parse(text, name, &o).map_err(to_py)?;
        Ok(Scene::new(s, name.to_string()))
    }

    /// A new scene with `key` set to `value`, as `--set key=value` sets it:
    /// the defaults that follow from the changed key are derived afresh.
    /// A string value is read like the text after `=` on the command line
    /// (`"gpu"`, `"0.5"`, `"[4, 8]"`); bool, int, float, list and dict
    /// values are taken as they are.
    fn set(&self, key: &str, value: &Bound<'_, PyAny>) -> PyResult<Scene> {
        let o = make_override(key, value)?;
        let s = self.inner.with(&[o]).map_err(to_py)?;
        Ok(Scene::new(s, self.name.clone()))
    }

    /// A new scene with several overrides applied together (a dict
    /// `{key: value}` or a list of `"key=value"` strings), for changes that
    /// are only valid together (a smaller box and smaller intruders, say).
    fn set_many(&self, overrides: &Bound<'_, PyAny>) -> PyResult<Scene> {
        let o = overrides_of(Some(overrides))?;
        let s = self.inner.with(&o).map_err(to_py)?;
        Ok(Scene::new(s, self.name.clone()))
    }

    /// The resolved scene as TOML text with every default written out
    /// (what `casimir scene` prints and a run writes as scene.toml).
    #[getter]
    fn toml(&self) -> String {
        self.inner.to_toml()
    }

    /// The scene's name: the preset, the file's stem, or `from_toml`'s name.
    #[getter]
    fn name(&self) -> &str {
        &self.name
    }

    /// Grains per replica.
    #[getter]
    fn grains(&self) -> usize {
        self.inner.grains
    }

    /// The box (Lx, Ly) in d.
    #[getter(r#box)]
    fn box_(&self) -> (f64, f64) {
        (self.inner.lx, self.inner.ly)
    }

    /// Number density over the area outside the intruders (d⁻²).
    #[getter]
    fn density(&self) -> f64 {
        self.inner.density
    }

    /// Normal restitution α.
    #[getter]
    fn restitution(&self) -> f64 {
        self.inner.restitution
    }

    /// `"event"` or `"gpu"`: the engine that runs the scene.
    #[getter]
    fn engine(&self) -> &'static str {
        self.inner.engine.name()
    }

    /// Random seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.seed
    }

    /// Independent replicas run together.
    #[getter]
    fn replicas(&self) -> u32 {
        self.inner.replicas
    }

    /// Measured duration per replica (t0).
    #[getter]
    fn duration(&self) -> f64 {
        self.t0(self.inner.duration)
    }

    /// Unmeasured equilibration (t0).
    #[getter]
    fn equilibration(&self) -> f64 {
        self.t0(self.inner.equilibration)
    }

    /// Force window (t0), or None without windows.
    #[getter]
    fn window(&self) -> Option<f64> {
        self.inner.window.map(|w| self.t0(w))
    }

    /// Time between two snapshots (t0), or None when the run writes none.
    #[getter]
    fn snapshot_every(&self) -> Option<f64> {
        self.inner.snapshots.map(|s| self.t0(s))
    }

    /// Simulated time of a whole run per replica, equilibration included (t0).
    #[getter]
    fn planned_t0(&self) -> f64 {
        self.inner.planned_t0()
    }

    /// The intruders: a list of dicts with `x`, `y` (centre, d) and
    /// `diameter` (d).
    #[getter]
    fn intruders<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.inner
            .intruders
            .iter()
            .map(|i| {
                let d = PyDict::new(py);
                d.set_item("x", i.x)?;
                d.set_item("y", i.y)?;
                d.set_item("diameter", i.diameter)?;
                Ok(d)
            })
            .collect()
    }

    /// Advice on the run lengths against the box's shear relaxation time
    /// (the command line prints it as `note:` lines); the scene runs as given.
    #[getter]
    fn advice(&self) -> Vec<String> {
        self.inner.advice.clone()
    }

    /// The names of the built-in scenes.
    #[staticmethod]
    fn presets() -> Vec<&'static str> {
        PRESET_NAMES.to_vec()
    }

    fn __repr__(&self) -> String {
        let s = &self.inner;
        format!(
            "Scene({:?}: {} engine, {} grains, box {} × {} d, n = {} d⁻², α = {}, {} intruders, {} t0 measured, seed {})",
            self.name,
            s.engine.name(),
            s.grains,
            s.lx,
            s.ly,
            s.density,
            s.restitution,
            s.intruders.len(),
            self.t0(s.duration),
            s.seed
        )
    }

    /// Two scenes are equal when their resolved TOML is.
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<Scene>()
            .is_ok_and(|o| o.get().inner.to_toml() == self.inner.to_toml())
    }

    fn __hash__(&self) -> u64 {
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        self.inner.to_toml().hash(&mut h);
        h.finish()
    }

    /// Pickles as the scene it was given (its file with its overrides), so
    /// that `set` on the copy derives defaults as on the original.
    #[allow(clippy::type_complexity)]
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, (String, Option<i32>, String))> {
        let ctor = slf.get_type().getattr("from_toml")?;
        let me = slf.get();
        let given = toml::to_string(&me.inner.given)
            .map_err(|e| crate::RunError::new_err(format!("cannot write the scene: {e}")))?;
        Ok((ctor, (given, None, me.name.clone())))
    }
}
