//! The intruders' heat sink and the cold layers it makes in the mean state
//! (docs/model.md, section 11, "The cold layers").
//!
//! A grain–intruder collision of restitution α_w takes (1 − α_w²) of the
//! grain's normal kinetic energy, so an inelastic intruder draws a steady
//! heat flux q (per unit length of its circle of closest approach) out of
//! the fluid. To first order in q the mean state is the steady response of
//! the same linear drift J as the fluctuations' to that flux: with no mean
//! flow the pressure is uniform, p_n δn̄ + p_T δT̄ = δp̄, and the energy
//! balance
//!
//!   0 = (κ/n0) Δ δT̄ + (μ/n0) Δ δn̄ − a δn̄ − b δT̄ − q ℓ/(n0 h²)
//!
//! (ℓ the wall length in each cell) makes a layer that is colder and denser
//! than the bulk. Around one disc of radius r0 in an unbounded fluid it is
//! δT̄ = −q ξ K0(r/ξ)/(κ_e K1(r0/ξ)) with κ_e = κ − μ p_T/p_n and
//! ξ² = κ_e/(n0 (b − a p_T/p_n)): at fixed pressure a colder cell is also
//! denser, which moves both the conduction and the cooling.
//!
//! The flux itself, with no fitted parameter, to first order in 1 − α_w:
//! grains of a Maxwellian at the wall strike it at n_w √(T_w/(2π m)) per
//! unit length and lose (1 − α_w²) T_w each on average over the flux, and
//! the elastic wall's contact theorem gives n_w T_w = p, so
//! q = (1 − α_w²) p √(T_w/(2π m)), with T_w the layer's own temperature at
//! each piece of wall ([`Sink::Kinetic`], solved for self-consistently).
//! This is the form docs/model.md took for its estimate of the sink before
//! the layers were measured. Its second order is not small at α_w = 0.8:
//! an incoming half-Maxwellian pushes the wall with (1 + α_w)/2 of its
//! n_w T_w, which gives 2/(1 + α_w) = 1.11 times this flux; the measured
//! sink and layers lie at or below the first-order one (docs/model.md,
//! "The cold layers"). [`Sink::PerLength`] takes a given uniform flux,
//! e.g. the one measured from the bulk temperature.

use super::grid::{Boundary, Grid};
use super::langevin::{Coefficients, Wall};
use super::mean::{STEADY_ITERATIONS, STEADY_TOLERANCE, steady};
use super::operator::Fields;
use crate::error::{Error, Result};
use crate::theory::hydro::Hydrodynamics;

/// The heat flux the intruders draw, per unit length of their surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Sink {
    /// (1 − α_w²) p √(T_w/(2π m)) at the layer's own wall temperature T_w,
    /// for grain–intruder restitution α_w in (0, 1].
    Kinetic {
        /// α_w.
        restitution: f64,
    },
    /// A given flux q ≥ 0 (e0 d⁻¹ t0⁻¹).
    PerLength(f64),
}

/// The first-order mean state around heat-sinking intruders.
#[derive(Debug, Clone, PartialEq)]
pub struct ColdLayers {
    /// δn̄ and δT̄ on cells (ū = 0 to the solver's tolerance).
    pub fields: Fields,
    /// The flux q (e0 d⁻¹ t0⁻¹), its mean over the wall for the local
    /// kinetic sink.
    pub flux: f64,
    /// The intruders' wall length on the grid, Σ ℓ (d).
    pub wall_length: f64,
    /// T0 + the wall-length-weighted δT̄ of the wall cells (e0).
    pub wall_temperature: f64,
    /// The fluid's mean δT̄ (e0) over its cells, each of area h² as the
    /// drift counts them: the change of the mean kinetic temperature of all
    /// grains (the drift keeps Σ δn̄ = 0 over the same cells, so the
    /// density's share cancels to first order).
    pub mean_shift: f64,
}

/// The length (d) of the intruders' surface in each cell.
///
/// On cut cells the surface in a cell is a segment, whose outward normal
/// times length the cell's open faces give exactly (the normals of a
/// closed curve sum to zero): ℓ = h |(a_right − a_left, a_up − a_down)|.
/// On a staircase it is h per face between the cell and a solid one, so a
/// disc's steps are 4/π times its perimeter and a given flux per unit
/// length draws that much more heat there; `casimir theory layers` takes
/// cut cells.
pub fn wall_lengths(g: &Grid) -> Vec<f64> {
    let (ax, ay) = (&g.aperture_x, &g.aperture_y);
    (0..g.cells())
        .map(|k| {
            if !g.is_fluid(k) {
                return 0.0;
            }
            let [left, right, down, up] = g.nbrs[k];
            match g.boundary {
                Boundary::Cut => g.h * (ax[right] - ax[k]).hypot(ay[up] - ay[k]),
                Boundary::Staircase => {
                    g.h * [left, right, down, up]
                        .iter()
                        .filter(|&&m| !g.is_fluid(m))
                        .count() as f64
                }
            }
        })
        .collect()
}

/// The kinetic flux (1 − α_w²) p √(T_w/(2π)) (m = 1) of a wall of
/// restitution `restitution` under pressure `pressure` at wall
/// temperature `wall_temperature`.
pub fn kinetic_flux(restitution: f64, pressure: f64, wall_temperature: f64) -> f64 {
    (1.0 - restitution * restitution)
        * pressure
        * (wall_temperature.max(0.0) / (2.0 * std::f64::consts::PI)).sqrt()
}

/// The continuum layer's thickness ξ = √(κ_e/(n0 (b − a p_T/p_n))) (d)
/// with κ_e = κ − μ p_T/p_n: the decay length of δT̄ at fixed pressure
/// (module docs).
pub fn layer_thickness(coef: &Coefficients) -> f64 {
    let ratio = coef.p_t / coef.p_n;
    ((coef.kappa - coef.mu * ratio) / (coef.n0 * (coef.b - coef.a * ratio))).sqrt()
}

/// Most fixed-point iterations of the kinetic flux; each shrinks the
/// error by about |∂q/∂T_w · ∂T_w/∂q| = q |∂T_w/∂q|/(2 T_w), 0.1 for the
/// force table's layers.
const KINETIC_ITERATIONS: usize = 40;

/// The relative change of the kinetic flux at which its iteration stops.
const KINETIC_TOLERANCE: f64 = 1e-7;

/// The cold layers of `hydro`'s fluid on `grid` (its obstacles are the
/// intruders) with the heat sink `sink`.
///
/// The kinetic sink is local: each wall cell draws
/// (1 − α_w²) p √(T_w/2π) at its own temperature, so a wall facing a
/// colder fluid (the gap between two intruders) draws less. It is solved
/// by fixed-point iteration, one steady solve per step.
pub fn cold_layers(grid: &Grid, hydro: &Hydrodynamics, sink: Sink) -> Result<ColdLayers> {
    let wall = match grid.boundary {
        Boundary::Cut => Wall::FreeSlip,
        Boundary::Staircase => Wall::NoSlip,
    };
    let coef = Coefficients::of(hydro, wall);
    let lengths = wall_lengths(grid);
    let total: f64 = lengths.iter().sum();
    if total <= 0.0 {
        return Err(Error::input(
            "obstacles",
            "the grid holds no wall to draw heat through",
        ));
    }
    // Means over the fluid cells, each of area h² as the drift counts them
    // (its mass is Σ δn̄ over them).
    let fluid: Vec<usize> = (0..grid.cells()).filter(|&k| grid.is_fluid(k)).collect();
    let mean =
        |v: &dyn Fn(usize) -> f64| fluid.iter().map(|&k| v(k)).sum::<f64>() / fluid.len() as f64;
    let volume = coef.n0 * grid.h * grid.h;
    // The steady state of the per-cell fluxes `q` (zero off the wall).
    let solve = |q: &[f64]| -> Result<Fields> {
        let mut source = Fields::zeros(grid.cells());
        for ((s, l), q) in source.t.iter_mut().zip(&lengths).zip(q) {
            *s = -l * q / volume;
        }
        steady(grid, &coef, &source, STEADY_TOLERANCE, STEADY_ITERATIONS)
            .map_err(|e| Error::Runtime(format!("the cold layers' steady state: {e}")))
    };
    let fields = match sink {
        Sink::PerLength(q) => {
            if !(q >= 0.0 && q.is_finite()) {
                return Err(Error::input(
                    "sink",
                    format!("must be a flux in [0, ∞) e0/(d t0), got {q}"),
                ));
            }
            solve(&vec![q; grid.cells()])?
        }
        Sink::Kinetic { restitution } => {
            if !(restitution > 0.0 && restitution <= 1.0) {
                return Err(Error::input(
                    "restitution",
                    format!("the intruders' restitution must be in (0, 1], got {restitution}"),
                ));
            }
            let mut x = Fields::zeros(grid.cells());
            let mut q = vec![0.0; grid.cells()];
            let mut converged = false;
            for _ in 0..KINETIC_ITERATIONS {
                // The pressure is uniform; where mass moves into the
                // layers, it shifts by p_n δn̄ + p_T δT̄ (the same in every
                // cell once ū = 0, so its mean is it).
                let p = hydro.pressure + mean(&|k| coef.p_n * x.n[k] + coef.p_t * x.t[k]);
                let next: Vec<f64> = (0..grid.cells())
                    .map(|k| {
                        if lengths[k] > 0.0 {
                            kinetic_flux(restitution, p, coef.t0 + x.t[k])
                        } else {
                            0.0
                        }
                    })
                    .collect();
                let change = next
                    .iter()
                    .zip(&q)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                let scale = next.iter().fold(0.0f64, |m, v| m.max(*v));
                q = next;
                if scale == 0.0 {
                    converged = true;
                    break;
                }
                x = solve(&q)?;
                if change <= KINETIC_TOLERANCE * scale {
                    converged = true;
                    break;
                }
            }
            if !converged {
                return Err(Error::Runtime(format!(
                    "the kinetic sink did not settle in {KINETIC_ITERATIONS} iterations: the layers are too deep for a first-order mean state (take a sink closer to elastic)"
                )));
            }
            x
        }
    };
    let drawn: f64 = match sink {
        Sink::PerLength(q) => q * total,
        Sink::Kinetic { .. } => {
            // Σ n0 h² (a δn̄ + b δT̄) = −Σ q ℓ in the steady state.
            -fluid
                .iter()
                .map(|&k| volume * (coef.a * fields.n[k] + coef.b * fields.t[k]))
                .sum::<f64>()
        }
    };
    let at_wall: f64 = lengths
        .iter()
        .zip(&fields.t)
        .map(|(l, t)| l * t)
        .sum::<f64>()
        / total;
    Ok(ColdLayers {
        mean_shift: mean(&|k| fields.t[k]),
        flux: drawn / total,
        wall_length: total,
        wall_temperature: coef.t0 + at_wall,
        fields,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::theory::boundary::grid::Obstacle;
    use crate::theory::meanfield::HomogeneousState;

    /// K0 and K1 by Abramowitz and Stegun 9.8.5–9.8.8 (|error| < 2·10⁻⁷
    /// relative for x ≥ 2, 10⁻⁸ absolute in the series below).
    fn bessel_k(x: f64) -> (f64, f64) {
        if x <= 2.0 {
            let t = (x / 3.75).powi(2);
            let i0 = 1.0
                + t * (3.5156229
                    + t * (3.0899424
                        + t * (1.2067492 + t * (0.2659732 + t * (0.0360768 + t * 0.0045813)))));
            let i1 = x
                * (0.5
                    + t * (0.87890594
                        + t * (0.51498869
                            + t * (0.15084934
                                + t * (0.02658733 + t * (0.00301532 + t * 0.00032411))))));
            let y = x * x / 4.0;
            let k0 = -(x / 2.0).ln() * i0
                + (-0.57721566
                    + y * (0.42278420
                        + y * (0.23069756
                            + y * (0.03488590
                                + y * (0.00262698 + y * (0.00010750 + y * 0.0000074))))));
            let k1 = (x / 2.0).ln() * i1
                + (1.0
                    + y * (0.15443144
                        + y * (-0.67278579
                            + y * (-0.18156897
                                + y * (-0.01919402 + y * (-0.00110404 + y * (-0.00004686)))))))
                    / x;
            (k0, k1)
        } else {
            let y = 2.0 / x;
            let s = (-x).exp() / x.sqrt();
            let k0 = s
                * (1.25331414
                    + y * (-0.07832358
                        + y * (0.02189568
                            + y * (-0.01062446
                                + y * (0.00587872 + y * (-0.00251540 + y * 0.00053208))))));
            let k1 = s
                * (1.25331414
                    + y * (0.23498619
                        + y * (-0.03655620
                            + y * (0.01504268
                                + y * (-0.00780353 + y * (0.00325614 + y * (-0.00068245)))))));
            (k0, k1)
        }
    }

    /// The bulk state of the force table: n = 0.366 d⁻², α = 0.8, Γ = 1.
    fn hydro() -> Hydrodynamics {
        Hydrodynamics::new(HomogeneousState::driven(0.366, 0.8, 1.0))
    }

    /// On cut cells the wall lengths of a disc of radius 4.5 d (the
    /// intruders' circle of closest approach) sum to its perimeter 2π r0
    /// within 0.5% at h = 1 d and 0.2% at h = 0.5 d: the exact chords of a
    /// circle are shorter than its arcs by (θ²/24) of each, θ ≈ h/r0.
    #[test]
    fn cut_wall_lengths_sum_to_the_perimeter_of_the_disc() {
        let r0 = 4.5;
        for (h, tol) in [(1.0, 5e-3), (0.5, 2e-3)] {
            let disc = Obstacle::Disc {
                x: 10.3,
                y: 9.7,
                radius: r0,
            };
            let g = Grid::with_boundary(20.0, 20.0, h, &[disc], Boundary::Cut).unwrap();
            let total: f64 = wall_lengths(&g).iter().sum();
            let perimeter = 2.0 * std::f64::consts::PI * r0;
            assert!(
                (total / perimeter - 1.0).abs() < tol,
                "h = {h}: {total} d against 2π r0 = {perimeter} d"
            );
        }
    }

    /// One disc of radius 4.5 d drawing q = 0.2 e0/(d t0) in a 40 d box:
    /// the grid's cold layer converges on the continuum's
    /// δT̄ = −q ξ K0(r/ξ)/(κ_e K1(r0/ξ)) (module docs), read as the drop
    /// from r = 12 d, where both have all but e^{−(12 − r0)/ξ} of it. At
    /// every cell from r0 + h to 12 d it is within 8% of the wall value at
    /// h = 0.5 d and 4% at h = 0.25 d, the error at least 40% smaller at
    /// the finer grid: first order in h, since a cut cell's scalars hold
    /// its whole area h² (measured: 6.6% and 3.3%, the grid's layer the
    /// weaker). The heat the fluid's cooling gives up,
    /// Σ n0 h² (a δn̄ + b δT̄), balances the flux q Σ ℓ to the solver's
    /// tolerance (10⁻⁶).
    #[test]
    fn one_disc_cold_layer_converges_on_the_continuum_bessel_layer() {
        let hydro = hydro();
        let coef = Coefficients::of(&hydro, Wall::FreeSlip);
        let ratio = coef.p_t / coef.p_n;
        let kappa_e = coef.kappa - coef.mu * ratio;
        let xi = (kappa_e / (coef.n0 * (coef.b - coef.a * ratio))).sqrt();
        let (r0, q, c, far) = (4.5, 0.2, (20.0, 20.0), 12.0);
        let (_, k1_wall) = bessel_k(r0 / xi);
        let continuum = |r: f64| -q * xi * bessel_k(r / xi).0 / (kappa_e * k1_wall);
        let wall_drop = continuum(r0) - continuum(far);
        let disc = Obstacle::Disc {
            x: c.0,
            y: c.1,
            radius: r0,
        };
        let mut errors = Vec::new();
        for (h, tol) in [(0.5, 0.08), (0.25, 0.04)] {
            let g = Grid::with_boundary(40.0, 40.0, h, &[disc], Boundary::Cut).unwrap();
            let layers = cold_layers(&g, &hydro, Sink::PerLength(q)).unwrap();
            let radius = |k: usize| {
                let (x, y) = g.centre(k);
                (x - c.0).hypot(y - c.1)
            };
            let ring: Vec<usize> = (0..g.cells())
                .filter(|&k| (radius(k) - far).abs() < 0.25)
                .collect();
            let grid_far =
                ring.iter().map(|&k| layers.fields.t[k]).sum::<f64>() / ring.len() as f64;
            let inside: Vec<usize> = (0..g.cells())
                .filter(|&k| radius(k) > r0 + h && radius(k) < far)
                .collect();
            let mut worst = 0.0f64;
            for &k in &inside {
                let (grid, want) = (
                    layers.fields.t[k] - grid_far,
                    continuum(radius(k)) - continuum(far),
                );
                worst = worst.max(((grid - want) / wall_drop).abs());
            }
            assert!(inside.len() > 1000, "{} cells checked", inside.len());
            assert!(
                worst < tol,
                "h = {h} d: the grid's layer is {worst:.4} of the wall drop off the Bessel layer"
            );
            errors.push(worst);
            let cooled: f64 = (0..g.cells())
                .filter(|&k| g.is_fluid(k))
                .map(|k| {
                    let f = &layers.fields;
                    coef.n0 * h * h * (coef.a * f.n[k] + coef.b * f.t[k])
                })
                .sum();
            let drawn = q * layers.wall_length;
            assert!(
                (cooled + drawn).abs() < 1e-6 * drawn,
                "h = {h} d: the fluid's cooling changes by {cooled} e0/t0, the wall draws {drawn}"
            );
        }
        assert!(
            errors[1] < 0.6 * errors[0],
            "the error does not fall with h: {errors:?}"
        );
    }

    /// The local kinetic sink is its own fixed point: the heat the fluid's
    /// cooling gives up is Σ ℓ (1 − α_w²) p √(T_w/2π) with every wall
    /// cell's own temperature and the pressure the layers leave, to 10⁻⁶
    /// (the iteration stops at a change of 10⁻⁷);
    /// two intruders 3 d apart (R = 12 d) draw less than 24 d apart, since
    /// the walls facing the shared cold gap draw less; the sink vanishes
    /// for elastic walls.
    #[test]
    fn kinetic_sink_is_its_own_fixed_point() {
        let hydro = hydro();
        let coef = Coefficients::of(&hydro, Wall::FreeSlip);
        let mut totals = Vec::new();
        for r in [12.0, 24.0] {
            let discs = [32.0 - 0.5 * r, 32.0 + 0.5 * r].map(|x| Obstacle::Disc {
                x,
                y: 32.0,
                radius: 4.5,
            });
            let g = Grid::with_boundary(64.0, 64.0, 1.0, &discs, Boundary::Cut).unwrap();
            let layers = cold_layers(&g, &hydro, Sink::Kinetic { restitution: 0.8 }).unwrap();
            let f = &layers.fields;
            let fluid: Vec<usize> = (0..g.cells()).filter(|&k| g.is_fluid(k)).collect();
            let weight: f64 = fluid.iter().map(|&k| g.cell_fraction[k]).sum();
            let shift = fluid
                .iter()
                .map(|&k| g.cell_fraction[k] * (coef.p_n * f.n[k] + coef.p_t * f.t[k]))
                .sum::<f64>()
                / weight;
            let want: f64 = wall_lengths(&g)
                .iter()
                .enumerate()
                .map(|(k, l)| l * kinetic_flux(0.8, hydro.pressure + shift, coef.t0 + f.t[k]))
                .sum();
            let drawn = layers.flux * layers.wall_length;
            assert!(
                (drawn - want).abs() < 1e-6 * want,
                "R = {r} d: the fluid gives up {drawn} e0/t0, its walls draw {want}"
            );
            assert!(layers.wall_temperature < coef.t0 && layers.mean_shift < 0.0);
            totals.push(drawn);
        }
        assert!(totals[0] < totals[1], "{totals:?}");
        let disc = Obstacle::Disc {
            x: 32.0,
            y: 32.0,
            radius: 4.5,
        };
        let g = Grid::with_boundary(64.0, 64.0, 1.0, &[disc], Boundary::Cut).unwrap();
        let elastic = cold_layers(&g, &hydro, Sink::Kinetic { restitution: 1.0 }).unwrap();
        assert_eq!(elastic.flux, 0.0);
    }

    /// A negative flux and a restitution outside (0, 1] are refused with
    /// the key named.
    #[test]
    fn bad_sinks_are_refused_by_name() {
        let disc = Obstacle::Disc {
            x: 8.0,
            y: 8.0,
            radius: 3.0,
        };
        let g = Grid::with_boundary(16.0, 16.0, 1.0, &[disc], Boundary::Cut).unwrap();
        for (sink, key) in [
            (Sink::PerLength(-0.1), "sink"),
            (Sink::Kinetic { restitution: 1.2 }, "restitution"),
        ] {
            match cold_layers(&g, &hydro(), sink) {
                Err(Error::Input(e)) => assert_eq!(e.key, key),
                other => panic!("{sink:?}: expected an input error, got {other:?}"),
            }
        }
    }
}
