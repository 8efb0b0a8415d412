//! The linear stochastic equations of [`super::super::hydro`] on the
//! staggered grid of [`super::grid`], integrated in time.
//!
//! Equations (fluid cells and open faces only; m = d = 1):
//!
//! - ∂t δn = −n0 D u;
//! - ∂t u = [−G(p_n δn + p_T δT) + η Δ_u u + γ G D u]/n0 + ξ_u;
//! - ∂t δT = −w D u + (κ/n0) Δ_N δT + (μ/n0) Δ_N δn − a δn − b δT + ξ_T,
//!
//! with w = (p0 + n0T0ζ_U)/n0, a = ∂(ζT)/∂n and b = ∂(ζT)/∂T, exactly the
//! drift M(k) of the Fourier theory with k replaced by the grid's
//! difference symbols. Δ_N is the cell Laplacian without flux through
//! walls (adiabatic intruders, and no mass or heat through them); Δ_u the
//! face Laplacian with u = 0 on the wall (no-slip) or, with
//! [`Wall::Slip`], with the tangential velocity free and only the normal
//! one zero.
//!
//! Noise, white in time, each term built as Lᵀw from the same difference
//! operator L as its dissipation (−Δ = LᵀL, −G D = DᵀD), so that the grid
//! keeps the fluctuation–dissipation pairing of the continuum:
//!
//! - bath: Γ/n0 per velocity component, independent on every face;
//! - internal: 2T0η/n0² LᵀL and 2T0γ/n0² DᵀD on u, 2κT0²/n0² LᵀL on δT;
//! - bath energy (optional): 2ΓT0/n0 on δT.
//!
//! For a linear system the stationary second moments depend on the noise
//! only through its covariance, so each increment is a uniform variate of
//! the right variance (cheaper than a Gaussian, same answer).
//!
//! Time stepping: Heun's predictor–corrector with the same noise in both
//! stages, whose stationary covariance is off by O(dt²) (for one mode of
//! rate λ, by −(λ dt)²/4), and which is stable for sound (|ω dt| small)
//! and for diffusion up to λ dt = 2.

use super::advection::Advection;
use super::cut;
use super::grid::{Boundary, Grid};
use super::layered::LayeredDrift;
use super::operator::{Fields, Operator, Scratch, drift};
use super::uniform::UniformMode;
use crate::theory::hydro::{Hydrodynamics, NoiseModel};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The velocity condition on an obstacle's surface.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Wall {
    /// u = 0: the grains' mean velocity vanishes at an immobile intruder.
    #[default]
    NoSlip,
    /// Only u·n = 0, the tangential velocity without a link to the wall in
    /// the face Laplacian. On a staircase this free slip still holds the
    /// fluid back: each step's closed normal face stops the flow along it,
    /// a spurious form stress of the steps (Adcroft and Marshall, Tellus A
    /// 50, 95 (1998)), so this lies between no slip and the free slip of
    /// a smooth disc; docs/model.md, section 11.
    Slip,
    /// u·n = 0 on cut cells ([`Boundary::Cut`]): the faces carry their
    /// apertures and the viscous stress leaves the wall traction-free, so
    /// that this converges on the free slip of a smooth disc as h falls
    /// (docs/model.md, "A wall that converges on free slip").
    FreeSlip,
}

impl Wall {
    /// Every condition.
    pub const ALL: [Wall; 3] = [Wall::NoSlip, Wall::Slip, Wall::FreeSlip];

    /// The name the command line and the Python package take.
    pub fn name(self) -> &'static str {
        match self {
            Wall::NoSlip => "no-slip",
            Wall::Slip => "slip",
            Wall::FreeSlip => "free-slip",
        }
    }

    /// How the grid holds the obstacles' surface for this condition.
    pub fn boundary(self) -> Boundary {
        match self {
            Wall::NoSlip | Wall::Slip => Boundary::Staircase,
            Wall::FreeSlip => Boundary::Cut,
        }
    }
}

/// The coefficients of the equations above for one homogeneous state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coefficients {
    /// n0 (d⁻²).
    pub n0: f64,
    /// T0 (e0).
    pub t0: f64,
    /// (∂p/∂n)_T (e0).
    pub p_n: f64,
    /// (∂p/∂T)_n (d⁻²).
    pub p_t: f64,
    /// w = (p0 + n0T0ζ_U)/n0 (e0).
    pub w: f64,
    /// Shear viscosity η.
    pub eta: f64,
    /// Bulk term γ of the longitudinal viscosity η + γ.
    pub bulk: f64,
    /// Thermal conductivity κ.
    pub kappa: f64,
    /// The δn-gradient heat-flux coefficient μ.
    pub mu: f64,
    /// a = ∂(ζT)/∂n.
    pub a: f64,
    /// b = ∂(ζT)/∂T.
    pub b: f64,
    /// Bath intensity Γ.
    pub gamma: f64,
    /// Which noises act.
    pub noise: NoiseModel,
    /// The wall condition.
    pub wall: Wall,
}

impl Coefficients {
    /// The coefficients of `hydro` with `wall`.
    pub fn of(hydro: &Hydrodynamics, wall: Wall) -> Self {
        let s = &hydro.state;
        let tr = &hydro.transport;
        Coefficients {
            n0: s.density,
            t0: s.temperature,
            p_n: hydro.pressure_dn,
            p_t: hydro.pressure_dt,
            w: hydro.heating_by_compression(),
            eta: tr.shear_viscosity,
            bulk: tr.bulk_viscosity,
            kappa: tr.thermal_conductivity,
            mu: tr.mu,
            a: s.cooling_dn(),
            b: s.cooling_dt(),
            gamma: s.gamma,
            noise: hydro.noise,
            wall,
        }
    }

    /// A time step (t0) with every diffusive rate below 0.7 of Heun's
    /// limit λ dt = 2 on spacing `h`: the fastest rate is about
    /// 8 D/h² + b with D the largest diffusivity.
    pub fn stable_time_step(&self, h: f64) -> f64 {
        let d = (self.kappa / self.n0)
            .max((self.eta + self.bulk) / self.n0)
            .max(self.mu.abs() / self.n0);
        let rate = 8.0 * d / (h * h) + self.b.abs() + self.a.abs();
        0.7 * 2.0 / rate
    }
}

/// The grid, its coefficients, the fields and the noise stream of one
/// replica.
#[derive(Debug, Clone)]
pub struct Integrator {
    /// The grid.
    pub grid: Grid,
    /// The coefficients.
    pub coef: Coefficients,
    /// Time step (t0).
    pub dt: f64,
    /// The present fields.
    pub fields: Fields,
    rng: ChaCha8Rng,
    noise: Fields,
    rate: Fields,
    predicted: Fields,
    op: Operator,
    /// The drift's work arrays and the terms added to it.
    terms: Terms,
    /// The uniform mode taken out after every step, when the fluid's
    /// centre-of-mass drift is removed.
    drift_free: Option<UniformMode>,
}

/// What makes the rate of a state beyond the homogeneous drift, and the
/// drift's work arrays: the one place the two stages of Heun's step take
/// their rates from.
#[derive(Debug, Clone)]
struct Terms {
    scratch: Scratch,
    /// The cold layers' local coefficients, when the fluctuations live on
    /// them.
    layers: Option<Box<LayeredDrift>>,
    /// The flow's self-advection, when the equations keep it.
    advection: Option<Advection>,
}

impl Terms {
    /// `rate` = the rate of `f`: the drift of `op`, the layers' correction
    /// (which reads the drift's D u) and the advection, in that order.
    fn rate(&mut self, g: &Grid, op: &Operator, f: &Fields, rate: &mut Fields) {
        drift(g, op, f, rate, &mut self.scratch);
        if let Some(l) = &mut self.layers {
            l.add(g, f, self.scratch.divergence(), rate);
        }
        if let Some(a) = &mut self.advection {
            a.add(g, f, rate);
        }
    }
}

/// √3: the half width of the uniform variate of unit variance.
const SQRT3: f64 = 1.732_050_807_568_877_2;

impl Integrator {
    /// Fields at rest on `grid`, noise from (`seed`, `replica`).
    pub fn new(grid: Grid, coef: Coefficients, dt: f64, seed: u64, replica: u64) -> Self {
        let cells = grid.cells();
        Integrator {
            grid,
            coef,
            dt,
            fields: Fields::zeros(cells),
            rng: ChaCha8Rng::seed_from_u64(seed ^ replica.wrapping_mul(0x9E37_79B9_7F4A_7C15)),
            noise: Fields::zeros(cells),
            rate: Fields::zeros(cells),
            predicted: Fields::zeros(cells),
            op: Operator::forward(&coef),
            terms: Terms {
                scratch: Scratch::new(cells),
                layers: None,
                advection: None,
            },
            drift_free: None,
        }
    }

    /// The same with the fluctuations on the cold layers' local
    /// coefficients ([`super::layered`]); the bath's noise only.
    pub fn with_layers(mut self, layers: LayeredDrift) -> crate::error::Result<Self> {
        if self.coef.noise.internal {
            return Err(crate::error::Error::input(
                "noise",
                "the cold layers' local drift takes the bath's noise only",
            ));
        }
        self.terms.layers = Some(Box::new(layers));
        Ok(self)
    }

    /// The same with the flow's advection of its own momentum, −∇·(u u)
    /// ([`super::advection`]), added to the drift: the equations are then
    /// no longer linear, and their noise's parts no longer add.
    pub fn with_advection(mut self) -> Self {
        self.terms.advection = Some(Advection::new(self.grid.cells()));
        self
    }

    /// The same with the fluid's centre-of-mass velocity removed after
    /// every step ([`super::uniform`]), the twin of the engines'
    /// `bath.remove_drift`. It draws no variate, so it keeps the noise
    /// stream of the same seed and replica.
    pub fn without_drift(mut self) -> Self {
        self.drift_free = Some(UniformMode::of(&self.grid));
        self
    }

    /// One uniform variate of unit variance.
    #[inline]
    fn unit(rng: &mut ChaCha8Rng) -> f64 {
        let u: u32 = rng.random();
        ((u as f64 + 0.5) * (1.0 / 4_294_967_296.0) - 0.5) * (2.0 * SQRT3)
    }

    /// Draws the noise increments of one step into `self.noise`.
    ///
    /// Every variate is drawn whether its face, cell or link is open or
    /// not, in an order set by the cell index alone: two grids of the same
    /// size with the same seed and replica then see the same noise on
    /// every face, cell and link they share. That is what makes the
    /// control geometry of [`super::balance::reynolds_force`] a control: its
    /// fluctuations follow the actual run's wherever the walls do not
    /// differ.
    fn draw_noise(&mut self) {
        let g = &self.grid;
        let c = &self.coef;
        let (h, dt) = (g.h, self.dt);
        let nz = &mut self.noise;
        let rng = &mut self.rng;
        for v in [&mut nz.n, &mut nz.t, &mut nz.ux, &mut nz.uy] {
            v.iter_mut().for_each(|x| *x = 0.0);
        }
        let cells = g.cells();
        let open = |on: bool, w: f64| if on { w } else { 0.0 };
        if c.noise.bath_momentum {
            let s = (c.gamma / c.n0 * dt).sqrt() / h;
            for k in 0..cells {
                let (wx, wy) = (Self::unit(rng), Self::unit(rng));
                nz.ux[k] += open(g.open_x[k], s * wx);
                nz.uy[k] += open(g.open_y[k], s * wy);
            }
        }
        if c.noise.bath_energy {
            let s = (2.0 * c.gamma * c.t0 / c.n0 * dt).sqrt() / h;
            for k in 0..cells {
                let w = Self::unit(rng);
                nz.t[k] += open(g.is_fluid(k), s * w);
            }
        }
        if !c.noise.internal {
            return;
        }
        if g.boundary == Boundary::Cut {
            cut::add_internal_noise(g, c, dt, nz, || Self::unit(rng));
            return;
        }
        let no_slip = c.wall == Wall::NoSlip;
        // Shear stress noise on the links of the face Laplacian: a link
        // between two open faces takes −w from one and +w to the other, a
        // link to a wall (where Δ_u sets u = 0) acts on its face alone.
        let s = (2.0 * c.t0 * c.eta * dt).sqrt() / (c.n0 * h * h);
        for k in 0..cells {
            let [left, right, down, up] = g.nbrs[k];
            let (ox, oy) = (&g.open_x, &g.open_y);
            let on = ox[k];
            link_noise(&mut nz.ux, k, left, on, ox[left], true, s, rng, false);
            link_noise(&mut nz.ux, k, right, on, ox[right], true, s, rng, true);
            link_noise(&mut nz.ux, k, down, on, ox[down], no_slip, s, rng, false);
            link_noise(&mut nz.ux, k, up, on, ox[up], no_slip, s, rng, true);
            let on = oy[k];
            link_noise(&mut nz.uy, k, down, on, oy[down], true, s, rng, false);
            link_noise(&mut nz.uy, k, up, on, oy[up], true, s, rng, true);
            link_noise(&mut nz.uy, k, left, on, oy[left], no_slip, s, rng, false);
            link_noise(&mut nz.uy, k, right, on, oy[right], no_slip, s, rng, true);
        }
        // Bulk stress noise G w, w white on fluid cells: 2T0γ/n0² DᵀD.
        let s = (2.0 * c.t0 * c.bulk * dt).sqrt() / (c.n0 * h * h);
        for k in 0..cells {
            let w = s * Self::unit(rng);
            if g.is_fluid(k) {
                // G w on the left/bottom faces of k gets +w, on the faces of
                // its right/upper neighbours −w (closed faces stay silent).
                if g.open_x[k] {
                    nz.ux[k] += w;
                }
                let [_, right, _, up] = g.nbrs[k];
                if g.open_x[right] {
                    nz.ux[right] -= w;
                }
                if g.open_y[k] {
                    nz.uy[k] += w;
                }
                if g.open_y[up] {
                    nz.uy[up] -= w;
                }
            }
        }
        // Heat-flux noise on the links between fluid cells (none through
        // walls: the intruders are adiabatic).
        let s = (2.0 * c.kappa * dt).sqrt() * c.t0 / (c.n0 * h * h);
        for k in 0..cells {
            let [_, right, _, up] = g.nbrs[k];
            for m in [right, up] {
                let w = s * Self::unit(rng);
                if g.is_fluid(k) && g.is_fluid(m) {
                    nz.t[k] -= w;
                    nz.t[m] += w;
                }
            }
        }
    }

    /// One Heun step: predictor ψ* = ψ + dt f(ψ) + ΔW, corrector
    /// ψ' = ψ + dt/2 [f(ψ) + f(ψ*)] + ΔW.
    pub fn step(&mut self) {
        self.draw_noise();
        if let Some(l) = &self.terms.layers {
            l.scale_noise(&mut self.noise);
        }
        let dt = self.dt;
        self.terms
            .rate(&self.grid, &self.op, &self.fields, &mut self.rate);
        let parts = self.predicted.parts_mut().into_iter().zip(
            self.fields
                .parts()
                .into_iter()
                .zip(self.rate.parts().into_iter().zip(self.noise.parts())),
        );
        for (p, (f, (r, z))) in parts {
            for (p, ((f, r), z)) in p.iter_mut().zip(f.iter().zip(r).zip(z)) {
                *p = f + dt * r + z;
            }
        }
        // ψ + dt/2 f(ψ) goes into the fields while f(ψ*) is computed.
        for (f, r) in self.fields.parts_mut().into_iter().zip(self.rate.parts()) {
            f.iter_mut().zip(r).for_each(|(f, r)| *f += 0.5 * dt * r);
        }
        self.terms
            .rate(&self.grid, &self.op, &self.predicted, &mut self.rate);
        let parts = self
            .fields
            .parts_mut()
            .into_iter()
            .zip(self.rate.parts().into_iter().zip(self.noise.parts()));
        for (f, (r, z)) in parts {
            for (f, (r, z)) in f.iter_mut().zip(r.iter().zip(z)) {
                *f += 0.5 * dt * r + z;
            }
        }
        if let Some(u) = &self.drift_free {
            u.remove(&mut self.fields);
        }
    }
}

/// The noise of one link of the face Laplacian at face `k` (open when
/// `on`) towards face `m` (open when `open`). One variate is drawn for
/// every link, used or not (see [`Integrator::draw_noise`]). Links between
/// two open faces take the variate drawn at the face on the lower side
/// (`forward` true means m is k's right or upper neighbour); a link to a
/// closed face is a wall link when `dirichlet` (Δ_u sets u = 0 there) and
/// absent otherwise.
#[allow(clippy::too_many_arguments)]
#[inline]
fn link_noise(
    z: &mut [f64],
    k: usize,
    m: usize,
    on: bool,
    open: bool,
    dirichlet: bool,
    s: f64,
    rng: &mut ChaCha8Rng,
    forward: bool,
) {
    let w = s * Integrator::unit(rng);
    if !on {
        return;
    }
    if open {
        if forward {
            z[k] -= w;
            z[m] += w;
        }
    } else if dirichlet {
        z[k] -= w;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::theory::boundary::adjoint::NoiseForm;
    use crate::theory::boundary::grid::Obstacle;
    use crate::theory::meanfield::HomogeneousState;

    /// Entry `i` of the fields laid end to end (δn, δT, u_x, u_y).
    fn entry(f: &Fields, cells: usize, i: usize) -> f64 {
        f.parts()[i / cells][i % cells]
    }

    /// The unit field of entry `i`.
    fn unit_field(cells: usize, i: usize) -> Fields {
        let mut f = Fields::zeros(cells);
        f.parts_mut()[i / cells][i % cells] = 1.0;
        f
    }

    /// Two grids of one size with the same seed and replica draw the same
    /// noise wherever their walls do not differ: every increment of δT,
    /// u_x and u_y at cells and faces more than two cells from any solid
    /// cell of either grid is equal bit for bit (the control variate of
    /// the momentum balance rests on this). The grids' discs sit on
    /// different rows; drawing only for open faces would shift the stream
    /// of the rows between them, and the test would fail there.
    #[test]
    fn grids_of_one_size_on_one_seed_share_the_noise_away_from_their_walls() {
        let hydro = Hydrodynamics::new(HomogeneousState::driven(0.366, 0.8, 1.0));
        let discs = |x: f64, y: f64| [x, 32.0 - x].map(|x| Obstacle::Disc { x, y, radius: 2.5 });
        for wall in [Wall::NoSlip, Wall::Slip] {
            let coef = Coefficients::of(&hydro, wall);
            let mut runs = [(6.0, 8.0), (8.0, 24.0)].map(|(x, y)| {
                let grid = Grid::new(32.0, 32.0, 1.0, &discs(x, y)).unwrap();
                Integrator::new(grid, coef, 0.01, 7, 3)
            });
            let far = |c: usize| {
                runs.iter().all(|it| {
                    (0..it.grid.cells()).all(|s| {
                        it.grid.is_fluid(s) || {
                            let (a, b) = (it.grid.centre(c), it.grid.centre(s));
                            (a.0 - b.0).abs().max((a.1 - b.1).abs()) > 2.5
                        }
                    })
                })
            };
            let shared: Vec<usize> = (0..runs[0].grid.cells()).filter(|&c| far(c)).collect();
            let between = shared
                .iter()
                .filter(|&&c| (runs[0].grid.centre(c).1 - 16.0).abs() < 4.0)
                .count();
            assert!(
                between >= 200,
                "{between} shared cells between the discs' rows"
            );
            for _ in 0..3 {
                runs.iter_mut().for_each(|it| it.draw_noise());
                for &c in &shared {
                    let [a, b] = [0, 1].map(|i| {
                        let nz = &runs[i].noise;
                        [nz.t[c], nz.ux[c], nz.uy[c]]
                    });
                    assert_eq!(a, b, "{wall:?}, cell {c}");
                    assert!(a.iter().all(|v| *v != 0.0));
                }
            }
        }
    }

    /// The increments the integrator draws have, per unit time, the noise
    /// covariance Q that the adjoint solution integrates
    /// (`adjoint::NoiseForm`, written apart from `draw_noise`): every
    /// variance and every covariance of a face with its right and upper
    /// neighbours and with the other component's face of its cell,
    /// E[ΔW_i ΔW_j]/dt = Q(e_i, e_j), within 5 standard errors of 20 000
    /// draws (about 4%, where a wrong wall link moves a wall face's
    /// variance by 15–30%), for both wall conditions, with all noises and
    /// with the internal noise alone, and on a cut-cell grid (slip). The
    /// adjoint's Q is tied to the drift
    /// by the equilibrium twin's Gibbs test in `mean.rs`; with both, the
    /// sampled noise keeps the fluctuation–dissipation pairing at walls.
    #[test]
    fn noise_increments_have_the_covariance_the_adjoint_integrates() {
        let hydro = Hydrodynamics::new(HomogeneousState::driven(0.366, 0.8, 1.0));
        let disc = Obstacle::Disc {
            x: 4.0,
            y: 4.0,
            radius: 2.0,
        };
        let cases = [
            (Boundary::Staircase, Wall::NoSlip),
            (Boundary::Staircase, Wall::Slip),
            (Boundary::Cut, Wall::FreeSlip),
        ];
        for (boundary, wall) in cases {
            let g = Grid::with_boundary(8.0, 8.0, 1.0, &[disc], boundary).unwrap();
            noise_matches_its_form(&hydro, &g, wall);
        }
    }

    fn noise_matches_its_form(hydro: &Hydrodynamics, g: &Grid, wall: Wall) {
        let cells = g.cells();
        let active = |i: usize| {
            let k = i % cells;
            match i / cells {
                0 | 1 => g.is_fluid(k),
                2 => g.open_x[k],
                _ => g.open_y[k],
            }
        };
        let mut pairs = Vec::new();
        for i in (0..4 * cells).filter(|&i| active(i)) {
            let (part, k) = (i / cells, i % cells);
            let [_, right, _, up] = g.nbrs[k];
            pairs.push((i, i));
            for j in [part * cells + right, part * cells + up] {
                if active(j) {
                    pairs.push((i, j));
                }
            }
            if part == 2 && active(3 * cells + k) {
                pairs.push((i, 3 * cells + k));
            }
        }
        {
            for noise in [hydro.noise, hydro.noise.part(false)] {
                let coef = Coefficients {
                    noise,
                    ..Coefficients::of(hydro, wall)
                };
                let dt = 0.01;
                let mut it = Integrator::new(g.clone(), coef, dt, 7, 0);
                let draws = 20_000;
                let mut sum = vec![0.0; pairs.len()];
                let mut sum2 = vec![0.0; pairs.len()];
                for _ in 0..draws {
                    it.draw_noise();
                    for (p, &(i, j)) in pairs.iter().enumerate() {
                        let v = entry(&it.noise, cells, i) * entry(&it.noise, cells, j) / dt;
                        sum[p] += v;
                        sum2[p] += v * v;
                    }
                }
                let q = NoiseForm::new(coef);
                for (p, &(i, j)) in pairs.iter().enumerate() {
                    let want = q.apply(g, &unit_field(cells, i), &unit_field(cells, j));
                    let mean = sum[p] / draws as f64;
                    let stderr = ((sum2[p] / draws as f64 - mean * mean) / draws as f64).sqrt();
                    assert!(
                        (mean - want).abs() <= 5.0 * stderr + 1e-12 * want.abs(),
                        "{:?}, {wall:?}, {noise:?}, entries {i} and {j}: sampled {mean} ± {stderr}, \
                         adjoint's Q {want}",
                        g.boundary
                    );
                }
            }
        }
    }
}
