//! Validation: a [`SceneFile`] becomes a [`Scene`] with every default filled
//! and every value inside its allowed range, or an error naming the key.
//!
//! One function per section of the file, called in this order (box,
//! intruders, grains, collisions, bath, initial, run, gpu, observe) so that
//! a section's checks may use the sections before it (the grains the box
//! and the intruders, the run's window the collision time, the snapshots'
//! size the particle count, the structure factors' modes the box), which is also the
//! order in which errors are reported. Each returns the
//! section's values in the file's units (d, e0, t0) and writes the section
//! back with every default filled, for `scene.toml`; [`resolve`] only
//! converts to the engines' units and assembles. A new key touches its
//! section's function and struct. Every number is checked to be finite
//! (TOML reads `nan` and `inf`), with an error naming its key.

mod geometry;
mod gpu;
mod material;
mod observe;
mod run;

use super::schedule;
use super::timestep::{Timescales, round_down};
use super::*;
use crate::physics::lattice::min_image_x;
use crate::theory::meanfield::HomogeneousState;
use geometry::*;
use gpu::*;
use material::*;
use observe::*;
use run::*;
pub use run::{DURATION_SHEAR_TIMES, EQUILIBRATION_SHEAR_TIMES};

/// Default collapse guard, in √(e0/m): contacts slower than this are elastic.
/// At thermal speeds a collision this slow has probability ~10⁻⁹, so the
/// guard only acts near inelastic collapse (where relative speeds shrink
/// geometrically).
pub const DEFAULT_COLLAPSE_SPEED: f64 = 1e-4;

/// Most grains a scene may have: the engines index grains with 32 bits and
/// keep `u32::MAX` for "no grain".
pub const MAX_GRAINS: u64 = u32::MAX as u64 - 1;

/// Most force windows a run may have (`run.duration / run.window`).
pub const MAX_WINDOWS: f64 = 1e7;

/// Shortest force window, as a fraction of the mean time between a grain's
/// collisions at the reference temperature: a window must be able to hold
/// a contact.
pub const MIN_WINDOW_COLLISION_TIMES: f64 = 1e-3;

/// Finest time step the engines must resolve at the end of a run (t0): the
/// simulation advances in intervals of at most 1 t0, whose ends must be
/// distinct and accurate.
pub const CLOCK_RESOLUTION_T0: f64 = 1e-6;

/// Longest run, `run.equilibration + run.duration` (t0): below it the f64
/// spacing of the clock (at most ε·t for a time t) stays within
/// [`CLOCK_RESOLUTION_T0`]; about 4.5·10⁹ t0.
pub const MAX_END_T0: f64 = CLOCK_RESOLUTION_T0 / f64::EPSILON;

/// Most bath kicks a run may expect to draw per replica, grains ×
/// (run.equilibration + run.duration)/bath.tau: at the event engine's few
/// 10⁶ events per second, 10¹⁵ kicks take years. A tiny `bath.tau`
/// (10⁻⁹ t0 on paper-l60 asks for 10¹⁶) would otherwise start a run that
/// never ends. (Replicas are bounded by memory, and a GPU step draws at
/// most `gpu.dt/bath.tau` ≤ 10 kicks per grain.)
pub const MAX_EXPECTED_KICKS: f64 = 1e15;

/// Most bytes a run's `snapshots.extxyz` may be expected to take (100 GB).
pub const MAX_SNAPSHOT_BYTES: f64 = 1e11;

/// Bytes per particle line of a snapshot, an upper estimate (species, three
/// coordinates, three velocity components, radius and kind, each number in
/// at most 22 characters).
pub const SNAPSHOT_LINE_BYTES: f64 = 170.0;

/// Most cells on one side of the field-map grid (`observe.grid`).
pub const MAX_GRID_SIDE: usize = 4096;

/// Most cells of the field-map grid, nx × ny (its sums take 40 bytes a cell
/// and travel with every checkpoint).
pub const MAX_GRID_CELLS: usize = 1 << 20;

/// Most wavevectors (one of each ±k pair) the structure factors may sample:
/// each sample costs grains × modes complex products, and the per-shell
/// block sums travel with every checkpoint.
pub const MAX_STRUCTURE_MODES: usize = 20_000;

/// Finest position the engines must resolve anywhere in the box (d): the
/// initial lattice leaves gaps of 10⁻⁶ d.
pub const POSITION_RESOLUTION: f64 = 1e-6;

/// Longest box side (d): below it the f64 spacing of positions (at most
/// ε·L) stays within [`POSITION_RESOLUTION`]; about 4.5·10⁹ d.
pub const MAX_SIDE: f64 = POSITION_RESOLUTION / f64::EPSILON;

/// Checks a scene file and fills defaults.
pub fn resolve(f: &SceneFile) -> Result<Scene> {
    let s = Sections::of(f)?;
    let mut scene = s.scene(s.file(), f);
    if s.gpu.dt.is_none() {
        // The default depends on the rest of the scene; it is written out
        // rounded down to three significant digits, so that the resolved
        // file gives the same dt when read again.
        let dt = s.scales.default_dt();
        scene.gpu.dt = dt * s.units.time;
        if let Some(g) = scene.resolved_file.gpu.as_mut() {
            g.dt = Some(dt);
        }
    }
    Ok(scene)
}

/// Every section resolved (file units), with what they give together: the
/// units, the initial temperature in them and the time scales.
struct Sections {
    bx: BoxDims,
    intruders: Vec<Intruder>,
    intruder_restitution: Option<f64>,
    grains: Grains,
    collisions: Collisions,
    bath: Option<BathE0>,
    initial: Initial,
    run: Run,
    gpu: Gpu,
    observe: ObserveE0,
    units: Units,
    initial_temperature: f64,
    scales: Timescales,
}

impl Sections {
    /// The sections in the module's order, each checked against those
    /// before it.
    fn of(f: &SceneFile) -> Result<Self> {
        check_version(f.version)?;
        let bx = resolve_box(&f.box_.clone().unwrap_or_default())?;
        let intruders = resolve_intruders(f.intruders.as_ref(), bx.lx, bx.ly)?;
        let intruder_restitution = resolve_intruder_restitution(f.intruders.as_ref(), &intruders)?;
        let grains = resolve_grains(&f.grains.clone().unwrap_or_default(), &bx, &intruders)?;
        let collisions = resolve_collisions(&f.collisions.clone().unwrap_or_default())?;
        let bath = resolve_bath(f.bath.as_ref())?;
        let initial = resolve_initial(
            &f.initial.clone().unwrap_or_default(),
            bath.as_ref(),
            &grains,
            &collisions,
        )?;
        let (units, initial_temperature) = units(bath.as_ref(), &initial);
        // In e0: without a bath the initial temperature is the energy unit.
        let scales = Timescales::of(
            grains.density,
            collisions.restitution,
            bath.is_some(),
            if bath.is_some() {
                initial.temperature
            } else {
                1.0
            },
            bx.lx.max(bx.ly),
        );
        let particles = grains.count + intruders.len();
        let run = resolve_run(
            &f.run.clone().unwrap_or_default(),
            &scales,
            units,
            particles,
        )?;
        let gpu = resolve_gpu(&f.gpu.clone().unwrap_or_default())?;
        check_kick_count(bath.as_ref(), &grains, &run, &gpu)?;
        let observe = resolve_observe(f.observe.as_ref(), &bx, &run, intruders.len())?;
        Ok(Sections {
            bx,
            intruders,
            intruder_restitution,
            grains,
            collisions,
            bath,
            initial,
            run,
            gpu,
            observe,
            units,
            initial_temperature,
            scales,
        })
    }

    /// The scene file with every default written out.
    fn file(&self) -> SceneFile {
        SceneFile {
            version: Some(SCENE_VERSION),
            box_: Some(self.bx.section()),
            grains: Some(self.grains.section()),
            collisions: Some(self.collisions.section()),
            bath: self.bath.as_ref().map(BathE0::section),
            intruders: intruders_section(&self.intruders, self.intruder_restitution),
            initial: Some(self.initial.section()),
            run: Some(self.run.section()),
            gpu: Some(self.gpu.section()),
            observe: self.observe.section(),
        }
    }

    /// The scene in the engines' units (`given`: the file as given).
    fn scene(&self, resolved_file: SceneFile, given: &SceneFile) -> Scene {
        let (u, run) = (self.units, &self.run);
        Scene {
            lx: self.bx.lx,
            ly: self.bx.ly,
            grains: self.grains.count,
            density: self.grains.density,
            restitution: self.collisions.restitution,
            intruder_restitution: self
                .intruder_restitution
                .unwrap_or(self.collisions.restitution),
            collapse_speed: self.collisions.collapse_speed * u.speed(),
            bath: self.bath.as_ref().map(|b| Bath {
                gamma: b.gamma,
                tau: b.tau * u.time,
                remove_drift: b.remove_drift,
            }),
            intruders: self.intruders.clone(),
            initial_temperature: self.initial_temperature,
            duration: run.duration * u.time,
            equilibration: run.equilibration * u.time,
            window: run.window.map(|w| w * u.time),
            seed: run.seed,
            engine: run.engine,
            replicas: run.replicas,
            gpu: GpuSettings {
                dt: self.gpu.dt.unwrap_or(f64::NAN) * u.time,
                bath_mode: self.gpu.bath_mode,
                steps_per_command_buffer: self.gpu.steps_per_command_buffer,
            },
            snapshots: run.snapshots.map(|e| e * u.time),
            observe: Observe {
                velocity_shape: self.observe.velocity_shape,
                local_shape: self.observe.local_shape.clone(),
                wall_profile: self.observe.wall_profile,
                plane_stress: self.observe.plane_stress,
                grid: self.observe.grid,
                structure: self
                    .observe
                    .structure
                    .map(|(every, kmax)| StructureSampling {
                        every: every * u.time,
                        kmax,
                    }),
            },
            units: u,
            shear_relaxation: self.scales.shear * u.time,
            advice: shear_advice(
                self.bath.is_some(),
                run.equilibration,
                run.duration,
                self.scales.shear,
            ),
            grains_key: self.grains.key,
            resolved_file,
            given: toml::Table::try_from(given).unwrap_or_default(),
        }
    }
}

// ---------------------------------------------------------------- helpers

/// `x` if it is a finite number, else an error naming `key` and what is
/// `allowed` (NaN and ±∞ are never in range, whatever the comparison says).
fn finite(key: &str, x: f64, allowed: &str) -> Result<f64> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(Error::input(
            key,
            format!("must be a finite number {allowed}, got {}", Num(x)),
        ))
    }
}

/// A required number > 0 (in `unit`).
fn positive(key: &str, v: Option<f64>, unit: &str) -> Result<f64> {
    match v {
        None => Err(Error::input(key, format!("missing; must be > 0 {unit}"))),
        Some(x) => {
            finite(key, x, &format!("> 0 {unit}"))?;
            if x > 0.0 {
                Ok(x)
            } else {
                Err(Error::input(
                    key,
                    format!("must be > 0 {unit}, got {}", Num(x)),
                ))
            }
        }
    }
}

/// An optional number >= 0 (in `unit`), `default` when absent.
fn non_negative(key: &str, v: Option<f64>, default: f64, unit: &str) -> Result<f64> {
    match v {
        None => Ok(default),
        Some(x) => {
            finite(key, x, &format!(">= 0 {unit}"))?;
            if x >= 0.0 {
                Ok(x)
            } else {
                Err(Error::input(
                    key,
                    format!("must be >= 0 {unit}, got {}", Num(x)),
                ))
            }
        }
    }
}

/// A number in a message: as written in a scene file where that is short,
/// else in exponent form (Rust prints 1e-300 with 300 digits).
struct Num(f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let a = self.0.abs();
        if a == 0.0 || !a.is_finite() || (1e-5..1e16).contains(&a) {
            write!(f, "{}", self.0)
        } else {
            write!(f, "{:e}", self.0)
        }
    }
}

/// A computed number in a message, to four decimals.
fn short(x: f64) -> String {
    if (1e-3..1e6).contains(&x.abs()) {
        format!("{x:.4}")
    } else {
        format!("{x:.4e}")
    }
}

/// The f64 spacing at `x`: the distance to the next larger magnitude (NaN
/// for ±∞ and NaN).
fn ulp(x: f64) -> f64 {
    let a = x.abs();
    f64::from_bits(a.to_bits() + 1) - a
}

// ---------------------------------------------------------------- version

fn check_version(v: Option<u32>) -> Result<()> {
    match v {
        Some(SCENE_VERSION) => Ok(()),
        Some(v) => Err(Error::input(
            "version",
            format!("this program reads version {SCENE_VERSION}, got {v}"),
        )),
        None => Err(Error::input(
            "version",
            format!("missing; write `version = {SCENE_VERSION}`"),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene(name: &str, sets: &[&str]) -> Result<Scene> {
        let o: Vec<Override> = sets.iter().map(|s| s.parse().unwrap()).collect();
        preset(name, &o)
    }

    fn refused(name: &str, sets: &[&str], key: &str) -> String {
        let e = scene(name, sets).expect_err(&format!("{sets:?} accepted"));
        let Error::Input(e) = e else {
            panic!("{sets:?}: not an input error: {e}")
        };
        assert_eq!(e.key, key, "{sets:?}: {e}");
        e.message
    }

    /// A resolved scene of 0.1 still reads: its `gpu.steps_per_submit` is
    /// the renamed `gpu.steps_per_command_buffer`.
    #[test]
    fn a_scene_of_0_1_reads_with_its_old_gpu_key() {
        let s = scene("paper-l60", &[]).unwrap();
        let old = s
            .to_toml()
            .replace("steps_per_command_buffer = 256", "steps_per_submit = 64");
        assert!(old.contains("steps_per_submit = 64"), "{old}");
        let again = parse(&old, "0.1", &[]).unwrap();
        assert_eq!(again.gpu.steps_per_command_buffer, 64);
    }

    /// Rerunning `scene.toml` repeats the scene: the resolved file resolves
    /// to the same scene.
    #[test]
    fn resolved_file_resolves_to_the_same_scene() {
        for name in PRESET_NAMES {
            for sets in [
                &[][..],
                &["run.engine=gpu", "run.replicas=3", "gpu.bath_mode=white"][..],
                &["box.lx=70", "grains.count=900", "run.window=2"][..],
                &[
                    "run.snapshots.every=5",
                    "observe.grid=[10,12]",
                    "observe.structure.every=2",
                    "observe.structure.kmax=1",
                ][..],
            ] {
                let Ok(s) = scene(name, sets) else { continue };
                let again = parse(&s.to_toml(), "resolved", &[]).unwrap();
                assert_eq!(
                    Scene {
                        grains_key: s.grains_key,
                        given: s.given.clone(),
                        ..again.clone()
                    },
                    s,
                    "{name} {sets:?}"
                );
                assert_eq!(again.to_toml(), s.to_toml());
            }
        }
    }

    #[test]
    fn the_end_time_bound_keeps_the_clock_spacing() {
        assert!((4.5e9..4.51e9).contains(&MAX_END_T0));
        for t0 in [1e-100, 1e-7, 0.3, 1.0, 7.9, 1e5, 1e100] {
            let end = MAX_END_T0 * t0;
            assert!(ulp(end) <= CLOCK_RESOLUTION_T0 * t0, "t0 = {t0}");
        }
        assert!(ulp(f64::INFINITY).is_nan());
        refused("paper-l60", &["run.duration=1e300"], "run.duration");
        refused("paper-l60", &["run.duration=4.6e9"], "run.duration");
        refused(
            "paper-l60",
            &["run.equilibration=1e10"],
            "run.equilibration",
        );
        refused(
            "paper-l60",
            &["run.equilibration=3e9", "run.duration=3e9"],
            "run.duration",
        );
        // Without a bath t0 comes from the temperature: the bound is in t0.
        refused(
            "elastic-disks",
            &["initial.temperature=1e6", "run.duration=5e9"],
            "run.duration",
        );
        scene(
            "elastic-disks",
            &["run.equilibration=1e9", "run.duration=3e9"],
        )
        .unwrap();
    }

    #[test]
    fn runs_expecting_too_many_kicks_are_refused() {
        // paper-l60: 1281 grains × 10120 t0 / τ; τ = 10⁻⁹ t0 asks for
        // 1.3·10¹⁶ kicks.
        let m = refused("paper-l60", &["bath.tau=1e-9"], "bath.tau");
        assert!(m.contains("1.2964e16 kicks") && m.contains("1e15"), "{m}");
        assert!(m.contains("at least 1.2964e-8 t0"), "{m}");
        scene("paper-l60", &["bath.tau=1.3e-8"]).unwrap();
        // The GPU's Poisson bath is bounded alike; its white mode kicks once
        // per step whatever τ.
        let gpu = ["run.engine=gpu", "bath.tau=1e-9"];
        refused("paper-l60", &gpu, "bath.tau");
        scene("paper-l60", &[gpu[0], gpu[1], "gpu.bath_mode=white"]).unwrap();
    }

    #[test]
    fn windows_are_bounded_by_count_and_collision_time() {
        // paper-l60: 1/ν0 = 0.330 t0 at T0 = 1.84 e0, 10020 t0 of run.
        let m = refused("paper-l60", &["run.window=1e-9"], "run.window");
        assert!(m.contains("[1.0020e-3, 10020] t0"), "{m}");
        scene("paper-l60", &["run.window=1.01e-3"]).unwrap();
        // A short run: the collision time is the bound.
        let sets = ["run.duration=1", "run.window=1e-4"];
        let m = refused("paper-l60", &sets, "run.window");
        assert!(m.contains("[3.3034e-4, 1] t0"), "{m}");
        let m = refused(
            "paper-l60",
            &["run.duration=1e-4", "run.window=1e-4"],
            "run.window",
        );
        assert!(m.contains("more than the run"), "{m}");
    }

    #[test]
    fn grain_counts_beyond_32_bit_indices_are_refused() {
        let m = refused("elastic-disks", &["box.size=1e7"], "box.size");
        assert!(m.contains("must be at most 108327 d"), "{m}");
        refused("elastic-disks", &["box.lx=1e7", "box.ly=1e6"], "box.lx");
        refused(
            "elastic-disks",
            &["box.size=1e6", "grains.count=4294967295"],
            "grains.count",
        );
        let s = scene(
            "elastic-disks",
            &["box.size=1e6", "grains.count=4294967294"],
        )
        .unwrap();
        assert_eq!((s.grains, s.grains_key), (4_294_967_294, "grains.count"));
        assert_eq!(scene("elastic-disks", &[]).unwrap().grains_key, "box.size");
        refused("elastic-disks", &["box.size=1e200"], "box.size");
    }

    #[test]
    fn non_finite_numbers_are_refused_naming_the_key() {
        let keys = [
            ("paper-l60", "box.size"),
            ("paper-l60", "box.lx"),
            ("paper-l60", "box.ly"),
            ("paper-l60", "grains.density"),
            ("paper-l60", "collisions.restitution"),
            ("paper-l60", "collisions.collapse_speed"),
            ("paper-l60", "bath.gamma"),
            ("paper-l60", "bath.tau"),
            ("paper-l60", "intruders.diameter"),
            ("paper-l60", "intruders.separation"),
            ("paper-l60", "initial.temperature"),
            ("paper-l60", "run.duration"),
            ("paper-l60", "run.equilibration"),
            ("paper-l60", "run.window"),
            ("paper-l60", "gpu.dt"),
        ];
        for (name, key) in keys {
            for v in ["nan", "inf", "-inf"] {
                let m = refused(name, &[&format!("{key}={v}")], key);
                assert!(m.contains("finite"), "{key}={v}: {m}");
            }
        }
        for (field, key) in [("x", "x"), ("y", "y"), ("diameter", "diameter")] {
            for v in ["nan", "inf", "-inf"] {
                let mut e = [("x", "10.0"), ("y", "10.0"), ("diameter", "2.0")];
                e.iter_mut().find(|(f, _)| *f == field).unwrap().1 = v;
                let list = format!(
                    "intruders.list=[{{ x = {}, y = {}, diameter = {} }}]",
                    e[0].1, e[1].1, e[2].1
                );
                refused("driven-bulk", &[&list], &format!("intruders.list[0].{key}"));
            }
        }
    }
}
