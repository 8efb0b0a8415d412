//! What to run (`[run]`): the lengths, windows, snapshots, engine and
//! replicas, the kicks a run expects, and the advice the shear relaxation
//! time gives on the lengths.

use super::*;

// ---------------------------------------------------------------- [run]

/// What to run, times in t0.
pub(super) struct Run {
    pub(super) duration: f64,
    pub(super) equilibration: f64,
    pub(super) window: Option<f64>,
    pub(super) seed: u64,
    pub(super) engine: EngineKind,
    pub(super) replicas: u32,
    /// Time between two snapshots (t0).
    pub(super) snapshots: Option<f64>,
}

pub(super) fn resolve_run(
    r: &RunSection,
    scales: &Timescales,
    units: Units,
    particles: usize,
) -> Result<Run> {
    let (duration, equilibration) = run_length(r.duration, r.equilibration, units.time)?;
    let window = match r.window {
        None => None,
        Some(w) => Some(run_window(w, duration, scales)?),
    };
    let snapshots = match &r.snapshots {
        None => None,
        Some(s) => Some(run_snapshots(s, duration, window, particles)?),
    };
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
    if replicas == 0 {
        return Err(Error::input(
            "run.replicas",
            format!("must be >= 1, got {replicas}"),
        ));
    }
    Ok(Run {
        duration,
        equilibration,
        window,
        seed: r.seed.unwrap_or(1),
        engine,
        replicas,
        snapshots,
    })
}

/// A sampling period `every` (t0) under `key`: within the run, and no
/// shorter than the run's intervals, at whose ends samples are taken (a
/// shorter period would be taken as one sample an interval, silently).
pub(super) fn sampling_period(
    key: &str,
    every: f64,
    duration: f64,
    window: Option<f64>,
) -> Result<f64> {
    if every > duration {
        return Err(Error::input(
            key,
            format!(
                "must be in (0, run.duration = {duration}] t0 (a sample at each multiple of it), got {}",
                Num(every)
            ),
        ));
    }
    let shortest = schedule::interval_length(duration, window, 1.0);
    if every < shortest * (1.0 - 1e-12) {
        return Err(Error::input(
            key,
            format!(
                "must be at least {} t0, the length of the run's intervals (samples are taken at \
                 their ends), got {}",
                Num(shortest),
                Num(every)
            ),
        ));
    }
    Ok(every)
}

/// `run.snapshots.every` (t0): a sampling period of the run
/// ([`sampling_period`]), and the expected file within
/// [`MAX_SNAPSHOT_BYTES`].
pub(super) fn run_snapshots(
    s: &SnapshotsSection,
    duration: f64,
    window: Option<f64>,
    particles: usize,
) -> Result<f64> {
    let key = "run.snapshots.every";
    let every = positive(key, s.every, "t0")?;
    sampling_period(key, every, duration, window)?;
    let frame = particles as f64 * SNAPSHOT_LINE_BYTES + 400.0;
    let frames = (duration / every)
        .floor()
        .min(schedule::interval_count(duration, window, 1.0) as f64);
    if frames * frame > MAX_SNAPSHOT_BYTES {
        let most = (MAX_SNAPSHOT_BYTES / frame).floor().max(1.0);
        return Err(Error::input(
            key,
            format!(
                "must be at least {:.4e} t0: {frames:.4e} snapshots of {particles} particles would \
                 take about {:.4e} bytes, more than the {MAX_SNAPSHOT_BYTES:e} a run may write",
                duration / most,
                frames * frame
            ),
        ));
    }
    Ok(every)
}

/// `run.duration` and `run.equilibration` (t0). Each, and their sum (the
/// end time), must keep the clock's f64 spacing in the engines' units
/// within [`CLOCK_RESOLUTION_T0`]: the run advances in intervals of at most
/// 1 t0, whose ends must be distinct and accurate (beyond about 9·10¹⁵ t0
/// they are not even distinct, and the run would never end). `t0` is the
/// time unit in the engines' units.
pub(super) fn run_length(
    duration: Option<f64>,
    equilibration: Option<f64>,
    t0: f64,
) -> Result<(f64, f64)> {
    let bound = |key: &str, x: f64, what: &str| {
        // x ≤ MAX_END_T0 implies the spacing bound (ε·t bounds the spacing at
        // t whatever the scale of t0); the spacing is also checked as such.
        if x <= MAX_END_T0 && ulp(x * t0) <= CLOCK_RESOLUTION_T0 * t0 {
            Ok(())
        } else {
            Err(Error::input(
                key,
                format!(
                    "{what} at most {MAX_END_T0:.4e} t0 (beyond, the f64 spacing of the clock \
                     exceeds {CLOCK_RESOLUTION_T0:e} t0), got {} t0",
                    Num(x)
                ),
            ))
        }
    };
    let duration = positive("run.duration", duration, "t0")?;
    bound("run.duration", duration, "must be")?;
    let equilibration = non_negative("run.equilibration", equilibration, 0.0, "t0")?;
    bound("run.equilibration", equilibration, "must be")?;
    bound(
        "run.duration",
        equilibration + duration,
        "must keep run.equilibration + run.duration",
    )?;
    Ok((duration, equilibration))
}

/// `run.window` (t0): within the run, at most [`MAX_WINDOWS`] of them, and
/// not shorter than [`MIN_WINDOW_COLLISION_TIMES`] mean collision times.
pub(super) fn run_window(w: f64, duration: f64, scales: &Timescales) -> Result<f64> {
    let allowed = format!("in (0, run.duration = {duration}] t0");
    finite("run.window", w, &allowed)?;
    if !(w > 0.0 && w <= duration) {
        return Err(Error::input(
            "run.window",
            format!("must be {allowed}, got {}", Num(w)),
        ));
    }
    let by_count = duration / MAX_WINDOWS;
    let by_collisions = MIN_WINDOW_COLLISION_TIMES * scales.collision;
    let min = by_count.max(by_collisions);
    if w < min {
        let why = format!(
            "at most {MAX_WINDOWS:e} windows in run.duration = {duration} t0, and at least \
             {MIN_WINDOW_COLLISION_TIMES:e} of the mean collision time 1/ν = {:.4e} t0 (Enskog, at \
             T = {} e0)",
            scales.collision,
            short(scales.temperature)
        );
        let msg = if min <= duration {
            format!(
                "must be in [{min:.4e}, {duration}] t0 ({why}), got {}",
                Num(w)
            )
        } else {
            format!(
                "must be at least {min:.4e} t0 ({why}), more than the run: lengthen run.duration \
                 or remove run.window, got {}",
                Num(w)
            )
        };
        return Err(Error::input("run.window", msg));
    }
    Ok(w)
}

impl Run {
    pub(super) fn section(&self) -> RunSection {
        RunSection {
            duration: Some(self.duration),
            equilibration: Some(self.equilibration),
            window: self.window,
            seed: Some(self.seed),
            engine: Some(self.engine.name().to_string()),
            replicas: Some(self.replicas),
            snapshots: self
                .snapshots
                .map(|every| SnapshotsSection { every: Some(every) }),
        }
    }
}

/// The run's expected number of bath kicks per replica within
/// [`MAX_EXPECTED_KICKS`], else an error naming `bath.tau` and the shortest
/// τ allowed. Only where kicks come at the bath's Poisson times (the event
/// engine, and the GPU's Poisson mode); the GPU's white mode kicks once per
/// step whatever τ.
pub(super) fn check_kick_count(
    bath: Option<&BathE0>,
    grains: &Grains,
    run: &Run,
    gpu: &Gpu,
) -> Result<()> {
    let Some(b) = bath else {
        return Ok(());
    };
    if run.engine == EngineKind::Gpu && gpu.bath_mode == BathMode::White {
        return Ok(());
    }
    let grain_time = grains.count as f64 * (run.equilibration + run.duration);
    let kicks = grain_time / b.tau;
    if kicks <= MAX_EXPECTED_KICKS {
        return Ok(());
    }
    Err(Error::input(
        "bath.tau",
        format!(
            "must be at least {:.4e} t0: the run expects grains × (run.equilibration + \
             run.duration)/bath.tau = {} × {} t0 / {} t0 = {kicks:.4e} kicks per replica, more \
             than the {MAX_EXPECTED_KICKS:e} a run may draw",
            grain_time / MAX_EXPECTED_KICKS,
            grains.count,
            Num(run.equilibration + run.duration),
            Num(b.tau)
        ),
    ))
}

/// Equilibration, in shear relaxation times, after which the slowest
/// mode's fluctuations have grown to 1 − e⁻⁴ = 98% of their stationary
/// size (a mode's variance relaxes at twice its amplitude's rate).
pub const EQUILIBRATION_SHEAR_TIMES: f64 = 2.0;

/// Measured time, in shear relaxation times, below which the temperature's
/// error reaches no plateau in a driven box (its slowest part decorrelates
/// over about one).
pub const DURATION_SHEAR_TIMES: f64 = 3.0;

/// What a driven scene's run lengths mean against its slowest shear mode:
/// a line of advice where the equilibration is shorter than one relaxation
/// time (its fluctuations then lack more than e⁻² of their size),
/// recommending [`EQUILIBRATION_SHEAR_TIMES`], and where the duration is
/// short of [`DURATION_SHEAR_TIMES`] (t0 throughout).
pub(super) fn shear_advice(
    bath: bool,
    equilibration: f64,
    duration: f64,
    shear: f64,
) -> Vec<String> {
    let mut advice = Vec::new();
    if !bath {
        return advice;
    }
    let eq = EQUILIBRATION_SHEAR_TIMES * shear;
    if equilibration < shear {
        advice.push(format!(
            "run.equilibration = {} t0 is shorter than the relaxation time of the box's slowest \
             shear mode ({} t0, L²/(4π²ν) with the Enskog viscosity): the long-wavelength \
             fluctuations, and T with them, are still growing when measurement starts; {} t0 \
             is enough",
            Num(equilibration),
            Num(round_down(shear, 3)),
            Num(round_down(eq, 3)),
        ));
    }
    let least = DURATION_SHEAR_TIMES * shear;
    if duration < least {
        advice.push(format!(
            "run.duration = {} t0 is shorter than {DURATION_SHEAR_TIMES} shear relaxation times \
             ({} t0): the temperature's error may reach no plateau",
            Num(duration),
            Num(round_down(least, 3)),
        ));
    }
    advice
}
