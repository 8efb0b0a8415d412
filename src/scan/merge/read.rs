//! A point's results read back: its summary.json as the type that wrote
//! it, and the theory's force beside it.

use crate::error::{Error, Result};
use crate::output;
use crate::output::summary::{ForceSummary, Summary};
use crate::scene::{self, Scene};
use crate::theory::force::{Geometry, KernelModel, PressureKernel};
use crate::theory::hydro::Hydrodynamics;
use crate::theory::ksum::{Cutoff, PressureModel, Regularisation, Spectrum};
use crate::theory::meanfield::HomogeneousState;
use std::collections::HashMap;
use std::path::Path;

/// The theory's F·D/T0 at a point's (n, α, Γ, L, D, R).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TheoryForce {
    /// Full kernel, elastic equation of state.
    pub full: f64,
    /// k⁻² part, elastic.
    pub k2: f64,
    /// Full kernel, Enskog pressure.
    pub full_enskog: f64,
    /// k⁻² part, Enskog.
    pub k2_enskog: f64,
}

/// What a finished point measured (reported units): its summary.json,
/// read as the type that wrote it, and its scene.
#[derive(Debug, Clone)]
pub struct Measured {
    /// The point's summary.
    pub summary: Summary,
    /// Bath Γ (e0/t0) if driven.
    pub gamma: Option<f64>,
    /// Centre separation R of a pair of intruders (d).
    pub separation: Option<f64>,
    /// Their diameter D (d).
    pub diameter: Option<f64>,
    /// The theory beside it.
    pub theory: Option<TheoryForce>,
}

impl Measured {
    /// The box's width (d).
    pub fn lx(&self) -> f64 {
        self.summary.box_[0]
    }

    /// The box's height (d).
    pub fn ly(&self) -> f64 {
        self.summary.box_[1]
    }

    /// Number density over the free area (d⁻²).
    pub fn density(&self) -> f64 {
        self.summary.density
    }

    /// Restitution α.
    pub fn restitution(&self) -> f64 {
        self.summary.restitution
    }

    /// T (e0) and its standard error.
    pub fn temperature(&self) -> (f64, f64) {
        (self.summary.temperature, self.summary.temperature_stderr)
    }

    /// Mean-field T0 (e0), if defined.
    pub fn temperature_mean_field(&self) -> Option<f64> {
        self.summary.temperature_mean_field
    }

    /// The force summary, where the point has force windows.
    pub fn force(&self) -> Option<&ForceSummary> {
        self.summary.force.as_ref()
    }

    /// F·D/T0 and its error (needs T0 and D).
    pub fn reduced_t0(&self) -> Option<(f64, f64)> {
        let f = self.force()?;
        let s = self.diameter? / self.summary.temperature_mean_field?;
        Some((f.mean * s, f.stderr * s))
    }

    /// F·D/T with the measured T, and its error (that of F; T's relative
    /// error is a thousand times smaller).
    pub fn reduced_t(&self) -> Option<(f64, f64)> {
        let f = self.force()?;
        let s = self.diameter? / self.summary.temperature;
        Some((f.mean * s, f.stderr * s))
    }
}

/// Reads a finished point's folder.
pub(super) fn measured(folder: &Path, theory: &mut TheoryCache) -> Result<Measured> {
    let path = folder.join("summary.json");
    let text = output::io(&path, std::fs::read_to_string(&path))?;
    let summary: Summary = serde_json::from_str(&text)
        .map_err(|e| Error::Runtime(format!("{}: {e}", path.display())))?;
    let scene = scene::load(&folder.join("scene.toml"), &[])?;
    let (separation, diameter) = pair(&scene).unzip();
    let mut m = Measured {
        summary,
        gamma: scene.bath.map(|b| b.gamma),
        separation,
        diameter,
        theory: None,
    };
    m.theory = theory.point(&m);
    Ok(m)
}

/// The theory's forces for a scene with a symmetric pair of intruders in
/// a square driven box, cached per state.
pub(super) struct TheoryCache {
    models: HashMap<[u64; 3], Option<[KernelModel; 2]>>,
}

impl TheoryCache {
    pub(super) fn new() -> Self {
        TheoryCache {
            models: HashMap::new(),
        }
    }

    fn models(&mut self, n: f64, alpha: f64, gamma: f64) -> Option<[KernelModel; 2]> {
        *self
            .models
            .entry([n.to_bits(), alpha.to_bits(), gamma.to_bits()])
            .or_insert_with(|| {
                let state = HomogeneousState::try_driven(n, alpha, gamma).ok()?;
                let h = Hydrodynamics::new(state);
                let m = PressureModel::new(h, Cutoff::for_state(&h)).ok()?;
                Some([
                    KernelModel::new(m, PressureKernel::Elastic).ok()?,
                    KernelModel::new(m, PressureKernel::Enskog).ok()?,
                ])
            })
    }

    /// F·D/T0 of `kernel` (0 elastic, 1 Enskog) and `part`.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn force(
        &mut self,
        n: f64,
        alpha: f64,
        gamma: f64,
        l: f64,
        d: f64,
        r: f64,
        kernel: usize,
        part: Spectrum,
    ) -> Option<f64> {
        let m = self.models(n, alpha, gamma)?;
        let g = Geometry::new(l, d).ok()?;
        m[kernel]
            .reduced_force(&g, r, part, Regularisation::SubtractLargeK)
            .ok()
    }

    pub(super) fn point(&mut self, m: &Measured) -> Option<TheoryForce> {
        let (r, d, gamma) = (m.separation?, m.diameter?, m.gamma?);
        let s = &m.summary;
        if s.box_[0] != s.box_[1] || s.restitution >= 1.0 {
            return None;
        }
        let (n, a, l) = (s.density, s.restitution, s.box_[0]);
        let mut f = |k, p| self.force(n, a, gamma, l, d, r, k, p);
        Some(TheoryForce {
            full: f(0, Spectrum::Full)?,
            k2: f(0, Spectrum::InverseSquare)?,
            full_enskog: f(1, Spectrum::Full)?,
            k2_enskog: f(1, Spectrum::InverseSquare)?,
        })
    }
}

/// The separation and diameter of a symmetric pair on a horizontal line.
fn pair(scene: &Scene) -> Option<(f64, f64)> {
    let [a, b] = scene.intruders.as_slice() else {
        return None;
    };
    (a.y == b.y && a.diameter == b.diameter).then(|| {
        (
            crate::physics::lattice::min_image_x(b.x - a.x, scene.lx).abs(),
            a.diameter,
        )
    })
}
