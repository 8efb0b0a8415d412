//! What a run samples besides its tallies (`[observe]`).

use super::*;

// ---------------------------------------------------------------- [observe]

/// What the run samples, times in t0: the field-map grid, and the structure
/// factors' (every, kmax).
pub(super) struct ObserveE0 {
    pub(super) grid: Option<[usize; 2]>,
    pub(super) structure: Option<(f64, f64)>,
    pub(super) velocity_shape: bool,
    pub(super) local_shape: Option<Vec<f64>>,
    pub(super) wall_profile: Option<usize>,
    pub(super) plane_stress: Option<usize>,
}

/// Most cell sizes `observe.local_shape` may list.
pub const MAX_LOCAL_SHAPE_CELLS: usize = 16;

/// `observe.local_shape = [ℓ, …]`: cell sides in (0, the box's shorter
/// side] d, at most [`MAX_LOCAL_SHAPE_CELLS`] of them.
pub(super) fn observe_local_shape(sides: &[f64], bx: &BoxDims) -> Result<Vec<f64>> {
    let key = "observe.local_shape";
    let short = bx.lx.min(bx.ly);
    if sides.is_empty() || sides.len() > MAX_LOCAL_SHAPE_CELLS {
        return Err(Error::input(
            key,
            format!(
                "must list 1 to {MAX_LOCAL_SHAPE_CELLS} cell sides (d), got {}",
                sides.len()
            ),
        ));
    }
    for &l in sides {
        finite(key, l, &format!("in (0, {}] d", Num(short)))?;
        if !(l > 0.0 && l <= short) {
            return Err(Error::input(
                key,
                format!(
                    "cell sides must be in (0, {}] d (the box's shorter side), got {}",
                    Num(short),
                    Num(l)
                ),
            ));
        }
    }
    Ok(sides.to_vec())
}

/// Most angular bins `observe.wall_profile` may ask for (a tenth of a
/// degree each).
pub const MAX_WALL_BINS: usize = 3600;

/// `observe.wall_profile = B`: B in [1, [`MAX_WALL_BINS`]] bins, and the
/// scene must have an intruder to profile.
pub(super) fn observe_wall_profile(bins: i64, intruders: usize) -> Result<usize> {
    let key = "observe.wall_profile";
    if !(1..=MAX_WALL_BINS as i64).contains(&bins) {
        return Err(Error::input(
            key,
            format!("must be a number of angular bins in [1, {MAX_WALL_BINS}], got {bins}"),
        ));
    }
    if intruders == 0 {
        return Err(Error::input(
            key,
            "profiles the intruders' walls, but the scene has no intruders",
        ));
    }
    Ok(bins as usize)
}

/// Most height bins `observe.plane_stress` may ask for.
pub const MAX_PLANE_BINS: usize = 3600;

/// `observe.plane_stress = B`: B in [1, [`MAX_PLANE_BINS`]] bins.
pub(super) fn observe_plane_stress(bins: i64) -> Result<usize> {
    if !(1..=MAX_PLANE_BINS as i64).contains(&bins) {
        return Err(Error::input(
            "observe.plane_stress",
            format!("must be a number of height bins in [1, {MAX_PLANE_BINS}], got {bins}"),
        ));
    }
    Ok(bins as usize)
}

pub(super) fn resolve_observe(
    o: Option<&ObserveSection>,
    bx: &BoxDims,
    run: &Run,
    intruders: usize,
) -> Result<ObserveE0> {
    let Some(o) = o else {
        return Ok(ObserveE0 {
            grid: None,
            structure: None,
            velocity_shape: true,
            local_shape: None,
            wall_profile: None,
            plane_stress: None,
        });
    };
    let grid = o.grid.as_ref().map(|g| observe_grid(g)).transpose()?;
    let structure = o
        .structure
        .as_ref()
        .map(|s| observe_structure(s, bx, run))
        .transpose()?;
    let local_shape = o
        .local_shape
        .as_ref()
        .map(|l| observe_local_shape(l, bx))
        .transpose()?;
    let wall_profile = o
        .wall_profile
        .map(|b| observe_wall_profile(b, intruders))
        .transpose()?;
    let plane_stress = o.plane_stress.map(observe_plane_stress).transpose()?;
    Ok(ObserveE0 {
        grid,
        structure,
        velocity_shape: o.velocity_shape.unwrap_or(true),
        local_shape,
        wall_profile,
        plane_stress,
    })
}

/// `observe.grid = [nx, ny]`.
pub(super) fn observe_grid(g: &[i64]) -> Result<[usize; 2]> {
    let key = "observe.grid";
    let side = 1..=MAX_GRID_SIDE as i64;
    if g.len() != 2 || !g.iter().all(|n| side.contains(n)) {
        let shown: Vec<String> = g.iter().map(|n| n.to_string()).collect();
        return Err(Error::input(
            key,
            format!(
                "must be [nx, ny], two integers in [1, {MAX_GRID_SIDE}], got [{}]",
                shown.join(", ")
            ),
        ));
    }
    let (nx, ny) = (g[0] as usize, g[1] as usize);
    if nx * ny > MAX_GRID_CELLS {
        return Err(Error::input(
            key,
            format!(
                "must have at most {MAX_GRID_CELLS} cells nx × ny, got {nx} × {ny} = {}",
                nx * ny
            ),
        ));
    }
    Ok([nx, ny])
}

/// `observe.structure = { every, kmax }` (t0, d⁻¹): `kmax` must reach the
/// box's smallest |k| and keep the modes within [`MAX_STRUCTURE_MODES`].
pub(super) fn observe_structure(
    s: &StructureSection,
    bx: &BoxDims,
    run: &Run,
) -> Result<(f64, f64)> {
    let key = "observe.structure.every";
    let every = positive(key, s.every, "t0")?;
    sampling_period(key, every, run.duration, run.window)?;
    let key = "observe.structure.kmax";
    let kmax = positive(key, s.kmax, "d⁻¹")?;
    let kmin = std::f64::consts::TAU / bx.lx.max(bx.ly);
    if kmax < kmin * (1.0 - 1e-12) {
        return Err(Error::input(
            key,
            format!(
                "must be at least the box's smallest wavenumber 2π/max(Lx, Ly) = {} d⁻¹, got {}",
                short(kmin),
                Num(kmax)
            ),
        ));
    }
    // The count from the area of the half disc first: a huge kmax is refused
    // before its modes are listed.
    let estimate = kmax * kmax * bx.lx * bx.ly / (8.0 * std::f64::consts::PI);
    let modes = if estimate > 4.0 * MAX_STRUCTURE_MODES as f64 {
        usize::MAX
    } else {
        crate::physics::lattice::modes(bx.lx, bx.ly, kmax).len()
    };
    if modes > MAX_STRUCTURE_MODES {
        let most =
            (8.0 * std::f64::consts::PI * MAX_STRUCTURE_MODES as f64 / (bx.lx * bx.ly)).sqrt();
        return Err(Error::input(
            key,
            format!(
                "must keep the sampled wavevectors within {MAX_STRUCTURE_MODES} (one of each ±k \
                 pair; about kmax² Lx Ly/(8π)), i.e. kmax ≲ {} d⁻¹ in this {} × {} d box, got {}",
                short(most),
                bx.lx,
                bx.ly,
                Num(kmax)
            ),
        ));
    }
    Ok((every, kmax))
}

impl ObserveE0 {
    pub(super) fn section(&self) -> Option<ObserveSection> {
        Some(ObserveSection {
            grid: self.grid.map(|[nx, ny]| vec![nx as i64, ny as i64]),
            structure: self.structure.map(|(every, kmax)| StructureSection {
                every: Some(every),
                kmax: Some(kmax),
            }),
            velocity_shape: Some(self.velocity_shape),
            local_shape: self.local_shape.clone(),
            wall_profile: self.wall_profile.map(|b| b as i64),
            plane_stress: self.plane_stress.map(|b| b as i64),
        })
    }
}
