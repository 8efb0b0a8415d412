//! Validation: a [`SceneFile`] becomes a [`Scene`] with every default filled
//! and every value inside its allowed range, or an error naming the key.

use super::*;
use crate::theory::meanfield::HomogeneousState;

/// Default collapse guard, in √(e0/m): contacts slower than this are elastic.
/// At thermal speeds a collision this slow has probability ~10⁻⁹, so the
/// guard only acts near inelastic collapse (where relative speeds shrink
/// geometrically).
pub const DEFAULT_COLLAPSE_SPEED: f64 = 1e-4;

fn positive(key: &str, v: Option<f64>, unit: &str) -> Result<f64> {
    match v {
        None => Err(Error::input(key, format!("missing; must be > 0 {unit}"))),
        Some(x) if x.is_finite() && x > 0.0 => Ok(x),
        Some(x) => Err(Error::input(key, format!("must be > 0 {unit}, got {x}"))),
    }
}

/// Checks a scene file and fills defaults.
pub fn resolve(f: &SceneFile) -> Result<Scene> {
    match f.version {
        Some(SCENE_VERSION) => {}
        Some(v) => {
            return Err(Error::input(
                "version",
                format!("this program reads version {SCENE_VERSION}, got {v}"),
            ));
        }
        None => {
            return Err(Error::input(
                "version",
                format!("missing; write `version = {SCENE_VERSION}`"),
            ));
        }
    }

    // Box.
    let b = f.box_.clone().unwrap_or_default();
    let (lx, ly) = match (b.size, b.lx, b.ly) {
        (Some(_), Some(_), _) | (Some(_), _, Some(_)) => {
            return Err(Error::input(
                "box.size",
                "sets both sides; give either box.size or box.lx and box.ly",
            ));
        }
        (Some(s), None, None) => {
            let s = positive("box.size", Some(s), "d")?;
            (s, s)
        }
        (None, lx, ly) => (positive("box.lx", lx, "d")?, positive("box.ly", ly, "d")?),
    };

    // Intruders.
    let intruders = resolve_intruders(f.intruders.as_ref(), lx, ly)?;
    let free = free_area(lx, ly, &intruders);

    // Grains.
    let g = f.grains.clone().unwrap_or_default();
    let grains = match (g.count, g.density) {
        (Some(c), _) => {
            let n = c as f64 / free;
            if c == 0 || n > MAX_DENSITY {
                return Err(Error::input(
                    "grains.count",
                    format!(
                        "must give a density in (0, {MAX_DENSITY}] d⁻² over the free area {free:.1} d², got {c} ({n:.3} d⁻²)"
                    ),
                ));
            }
            c as usize
        }
        (None, Some(n)) if n.is_finite() && n > 0.0 && n <= MAX_DENSITY => {
            let c = (n * free).round() as usize;
            if c == 0 {
                return Err(Error::input(
                    "grains.density",
                    format!("gives no grain in the free area {free:.1} d²"),
                ));
            }
            c
        }
        (None, Some(n)) => {
            return Err(Error::input(
                "grains.density",
                format!(
                    "must be in (0, {MAX_DENSITY}] d⁻² (close packing is 1.1547; the initial lattice reaches {MAX_DENSITY}), got {n}"
                ),
            ));
        }
        (None, None) => {
            return Err(Error::input(
                "grains.density",
                "missing; give grains.density (d⁻²) or grains.count",
            ));
        }
    };
    let density = grains as f64 / free;

    // Contacts.
    let c = f.collisions.clone().unwrap_or_default();
    let restitution = match c.restitution {
        Some(a) if a > 0.0 && a <= 1.0 => a,
        Some(a) => {
            return Err(Error::input(
                "collisions.restitution",
                format!("must be in (0, 1], got {a}"),
            ));
        }
        None => {
            return Err(Error::input(
                "collisions.restitution",
                "missing; must be in (0, 1]",
            ));
        }
    };
    let collapse_speed_e0 = match c.collapse_speed {
        None => DEFAULT_COLLAPSE_SPEED,
        Some(v) if v.is_finite() && v >= 0.0 => v,
        Some(v) => {
            return Err(Error::input(
                "collisions.collapse_speed",
                format!("must be >= 0 √(e0/m), got {v}"),
            ));
        }
    };

    // Bath and units.
    let bath_file = f.bath.clone();
    let (bath_e0, units) = match &bath_file {
        Some(bf) => {
            let gamma = positive("bath.gamma", bf.gamma, "e0/t0")?;
            let tau = positive("bath.tau", bf.tau, "t0")?;
            (
                Some((gamma, tau, bf.remove_drift.unwrap_or(false))),
                Units::from_gamma(gamma),
            )
        }
        None => (None, Units::from_temperature(1.0)),
    };
    let init = f.initial.clone().unwrap_or_default();
    let initial_e0 = match (init.temperature, &bath_e0) {
        (Some(t), _) => positive("initial.temperature", Some(t), "e0")?,
        (None, Some(_)) if restitution < 1.0 => {
            HomogeneousState::driven(density, restitution, 1.0).temperature
        }
        (None, Some(_)) => {
            return Err(Error::input(
                "initial.temperature",
                "missing; needed with a bath and restitution = 1 (no steady state), must be > 0 e0",
            ));
        }
        (None, None) => 1.0,
    };
    // Without a bath the initial temperature is the energy unit, so the
    // engines start at T = 1 internally and report in units of it.
    let (units, initial_temperature) = if bath_e0.is_some() {
        (units, initial_e0 * units.energy)
    } else {
        (Units::from_temperature(initial_e0), initial_e0)
    };
    let bath = bath_e0.map(|(gamma, tau, remove_drift)| Bath {
        gamma,
        tau: tau * units.time,
        remove_drift,
    });

    // Run.
    let r = f.run.clone().unwrap_or_default();
    let duration = positive("run.duration", r.duration, "t0")?;
    let equilibration = match r.equilibration {
        None => 0.0,
        Some(e) if e.is_finite() && e >= 0.0 => e,
        Some(e) => {
            return Err(Error::input(
                "run.equilibration",
                format!("must be >= 0 t0, got {e}"),
            ));
        }
    };
    let window = match r.window {
        None => None,
        Some(w) if w.is_finite() && w > 0.0 && w <= duration => Some(w),
        Some(w) => {
            return Err(Error::input(
                "run.window",
                format!("must be in (0, run.duration = {duration}] t0, got {w}"),
            ));
        }
    };
    let seed = r.seed.unwrap_or(1);
    let engine = match r.engine.as_deref().unwrap_or("event") {
        "event" => EngineKind::Event,
        "gpu" => EngineKind::Gpu,
        other => {
            return Err(Error::input(
                "run.engine",
                format!("must be \"event\" or \"gpu\", got \"{other}\""),
            ));
        }
    };
    let replicas = r.replicas.unwrap_or(1);
    if replicas == 0 || (engine == EngineKind::Event && replicas != 1) {
        return Err(Error::input(
            "run.replicas",
            format!(
                "must be >= 1 (and 1 for the event engine: run seeds separately), got {replicas}"
            ),
        ));
    }

    // GPU settings (checked fully by the GPU engine, which knows its limits).
    let gf = f.gpu.clone().unwrap_or_default();
    let dt_t0 = match gf.dt {
        None => 0.002,
        Some(dt) => positive("gpu.dt", Some(dt), "t0")?,
    };
    let bath_mode = match gf.bath_mode.as_deref().unwrap_or("poisson") {
        "white" => BathMode::White,
        "poisson" => BathMode::Poisson,
        other => {
            return Err(Error::input(
                "gpu.bath_mode",
                format!("must be \"white\" or \"poisson\", got \"{other}\""),
            ));
        }
    };
    let steps_per_submit = match gf.steps_per_submit {
        None => 256,
        Some(s) if s >= 1 => s,
        Some(s) => {
            return Err(Error::input(
                "gpu.steps_per_submit",
                format!("must be >= 1, got {s}"),
            ));
        }
    };

    let resolved_file = SceneFile {
        version: Some(SCENE_VERSION),
        box_: Some(BoxSection {
            lx: Some(lx),
            ly: Some(ly),
            size: None,
        }),
        grains: Some(GrainsSection {
            density: None,
            count: Some(grains as u64),
        }),
        collisions: Some(CollisionsSection {
            restitution: Some(restitution),
            collapse_speed: Some(collapse_speed_e0),
        }),
        bath: bath_e0.map(|(gamma, tau, remove_drift)| BathSection {
            gamma: Some(gamma),
            tau: Some(tau),
            remove_drift: Some(remove_drift),
        }),
        intruders: (!intruders.is_empty()).then(|| IntrudersSection {
            diameter: None,
            separation: None,
            list: Some(
                intruders
                    .iter()
                    .map(|i| IntruderEntry {
                        x: i.x,
                        y: i.y,
                        diameter: i.diameter,
                    })
                    .collect(),
            ),
        }),
        initial: Some(InitialSection {
            temperature: Some(initial_e0),
        }),
        run: Some(RunSection {
            duration: Some(duration),
            equilibration: Some(equilibration),
            window,
            seed: Some(seed),
            engine: Some(engine.name().to_string()),
            replicas: Some(replicas),
        }),
        gpu: Some(GpuSection {
            dt: Some(dt_t0),
            bath_mode: Some(
                match bath_mode {
                    BathMode::White => "white",
                    BathMode::Poisson => "poisson",
                }
                .into(),
            ),
            steps_per_submit: Some(steps_per_submit),
        }),
    };

    Ok(Scene {
        lx,
        ly,
        grains,
        density,
        restitution,
        collapse_speed: collapse_speed_e0 * units.speed(),
        bath,
        intruders,
        initial_temperature,
        duration: duration * units.time,
        equilibration: equilibration * units.time,
        window: window.map(|w| w * units.time),
        seed,
        engine,
        replicas,
        gpu: GpuSettings {
            dt: dt_t0 * units.time,
            bath_mode,
            steps_per_submit,
        },
        units,
        resolved_file,
    })
}

fn resolve_intruders(sec: Option<&IntrudersSection>, lx: f64, ly: f64) -> Result<Vec<Intruder>> {
    let Some(sec) = sec else {
        return Ok(Vec::new());
    };
    let list = match (&sec.list, sec.diameter, sec.separation) {
        (Some(_), Some(_), _) | (Some(_), _, Some(_)) => {
            return Err(Error::input(
                "intruders.list",
                "give either intruders.list or intruders.diameter with intruders.separation",
            ));
        }
        (Some(list), None, None) => {
            for (k, i) in list.iter().enumerate() {
                let key = format!("intruders.list[{k}]");
                if !(i.x >= 0.0 && i.x < lx && i.y >= 0.0 && i.y < ly) {
                    return Err(Error::input(
                        format!("{key}.x"),
                        format!(
                            "centre ({}, {}) must lie in [0, {lx}) × [0, {ly}) d",
                            i.x, i.y
                        ),
                    ));
                }
                positive(&format!("{key}.diameter"), Some(i.diameter), "d")?;
            }
            list.iter()
                .map(|i| Intruder {
                    x: i.x,
                    y: i.y,
                    diameter: i.diameter,
                })
                .collect::<Vec<_>>()
        }
        (None, dia, sep) => {
            let d = positive("intruders.diameter", dia, "d")?;
            if 2.0 * d >= lx || d + 1.0 >= ly {
                return Err(Error::input(
                    "intruders.diameter",
                    format!(
                        "must be < min(Lx/2, Ly − d) = {} d so that the pair fits the box, got {d}",
                        (0.5 * lx).min(ly - 1.0)
                    ),
                ));
            }
            let r = positive("intruders.separation", sep, "d")?;
            if r <= d || lx - r <= d {
                return Err(Error::input(
                    "intruders.separation",
                    format!(
                        "must be in ({d}, {}) d so the intruders (D = {d}) overlap neither each other nor their periodic images in Lx = {lx}, got {r}",
                        lx - d
                    ),
                ));
            }
            vec![
                Intruder {
                    x: 0.5 * (lx - r),
                    y: 0.5 * ly,
                    diameter: d,
                },
                Intruder {
                    x: 0.5 * (lx + r),
                    y: 0.5 * ly,
                    diameter: d,
                },
            ]
        }
    };
    for (k, a) in list.iter().enumerate() {
        // An intruder wider than the box would overlap its own image, and a
        // grain must be able to pass beside it.
        if a.diameter + 1.0 >= lx.min(ly) {
            return Err(Error::input(
                "intruders.diameter",
                format!(
                    "must be < min(Lx, Ly) − d = {} d, got {}",
                    lx.min(ly) - 1.0,
                    a.diameter
                ),
            ));
        }
        for (j, b) in list.iter().enumerate().skip(k + 1) {
            let dx = min_image_x(a.x - b.x, lx);
            let dy = min_image_x(a.y - b.y, ly);
            if (dx * dx + dy * dy).sqrt() <= 0.5 * (a.diameter + b.diameter) {
                return Err(Error::input(
                    "intruders.list",
                    format!("intruders {k} and {j} overlap (periodic box {lx} × {ly} d)"),
                ));
            }
        }
    }
    Ok(list)
}

/// Minimum-image separation along a periodic axis of length `l`.
pub fn min_image_x(dx: f64, l: f64) -> f64 {
    dx - l * (dx / l).round()
}
