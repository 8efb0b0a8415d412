//! The initial state: non-overlapping positions clear of the intruders
//! (random insertion where it reaches the density, else a triangular lattice
//! with the intruders' discs cleared), Maxwellian velocities at the initial
//! temperature with zero total momentum.

use crate::error::{Error, Result};
use crate::physics::Vec2;
use crate::physics::rng::box_muller;
use crate::scene::{Intruder, Scene};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Area fraction up to which random insertion is used. Random sequential
/// adsorption of disks jams at φ ≈ 0.547 (Hinrichsen, Feder and Jøssang,
/// J. Stat. Phys. 44, 793 (1986)) and slows down well before; a lattice is
/// used above this value.
const RANDOM_INSERTION_MAX_PHI: f64 = 0.40;
/// Insertion attempts per grain before falling back to the lattice.
const ATTEMPTS_PER_GRAIN: usize = 200;

/// Grains' positions (in [0, Lx) × [0, Ly)) and velocities.
#[derive(Debug, Clone, PartialEq)]
pub struct InitialState {
    /// Positions (d).
    pub positions: Vec<Vec2>,
    /// Velocities (internal units).
    pub velocities: Vec<Vec2>,
}

/// Builds the initial state of `scene` for its seed (stream `replica`).
pub fn initial_state(scene: &Scene, replica: u32) -> Result<InitialState> {
    let mut rng = ChaCha8Rng::seed_from_u64(scene.seed ^ ((replica as u64) << 48) ^ 0x1417);
    let phi = std::f64::consts::PI / 4.0 * scene.density;
    let positions = if phi <= RANDOM_INSERTION_MAX_PHI {
        random_insertion(scene, &mut rng).map_or_else(|| lattice(scene, &mut rng), Ok)?
    } else {
        lattice(scene, &mut rng)?
    };
    let velocities = maxwellian(scene.grains, scene.initial_temperature, &mut rng);
    Ok(InitialState {
        positions,
        velocities,
    })
}

fn clear_of_intruders(p: Vec2, scene: &Scene) -> bool {
    scene.intruders.iter().all(|i: &Intruder| {
        let dx = crate::physics::lattice::min_image_x(p.x - i.x, scene.lx);
        let dy = crate::physics::lattice::min_image_x(p.y - i.y, scene.ly);
        let s = 0.5 * (i.diameter + 1.0) + LATTICE_GAP;
        dx * dx + dy * dy > s * s
    })
}

/// Random sequential insertion with a cell grid; `None` if it stalls.
fn random_insertion(scene: &Scene, rng: &mut ChaCha8Rng) -> Option<Vec<Vec2>> {
    let (lx, ly) = (scene.lx, scene.ly);
    let (nx, ny) = ((lx.floor() as usize).max(1), (ly.floor() as usize).max(1));
    let (cx, cy) = (lx / nx as f64, ly / ny as f64);
    let mut grid: Vec<Vec<u32>> = vec![Vec::new(); nx * ny];
    let mut pos: Vec<Vec2> = Vec::with_capacity(scene.grains);
    let mut attempts = 0usize;
    let budget = ATTEMPTS_PER_GRAIN * scene.grains + 10_000;
    while pos.len() < scene.grains {
        attempts += 1;
        if attempts > budget {
            return None;
        }
        let p = Vec2::new(rng.random::<f64>() * lx, rng.random::<f64>() * ly);
        if !clear_of_intruders(p, scene) {
            continue;
        }
        let (ix, iy) = (
            ((p.x / cx) as usize).min(nx - 1),
            ((p.y / cy) as usize).min(ny - 1),
        );
        let mut ok = true;
        'scan: for dy in [ny - 1, 0, 1] {
            for dx in [nx - 1, 0, 1] {
                let c = ((iy + dy) % ny) * nx + (ix + dx) % nx;
                for &j in &grid[c] {
                    let q = pos[j as usize];
                    let ddx = crate::physics::lattice::min_image_x(p.x - q.x, lx);
                    let ddy = crate::physics::lattice::min_image_x(p.y - q.y, ly);
                    if ddx * ddx + ddy * ddy <= 1.0 {
                        ok = false;
                        break 'scan;
                    }
                }
            }
        }
        if ok {
            grid[iy * nx + ix].push(pos.len() as u32);
            pos.push(p);
        }
    }
    Some(pos)
}

/// Smallest gap (d) left between lattice neighbours: touching grains
/// would collide at once in an endless cascade of zero-time contacts.
const LATTICE_GAP: f64 = 1e-6;

/// A triangular lattice (ny rows of spacing ay, nx columns of spacing ax,
/// alternate rows shifted by ax/2, periodic with ny even) with just enough
/// sites clear of the intruders, so neighbours are as far apart as the
/// density allows; then a random choice of N of those sites.
fn lattice(scene: &Scene, rng: &mut ChaCha8Rng) -> Result<Vec<Vec2>> {
    let (lx, ly) = (scene.lx, scene.ly);
    let fail = || {
        Error::input(
            "grains.density",
            format!(
                "{} grains do not fit on a lattice with gaps in the free area of the {lx} × {ly} d box",
                scene.grains
            ),
        )
    };
    // Sites wanted over the whole box, grown until enough are clear.
    let mut wanted = scene.grains as f64 * scene.area() / scene.free_area();
    for _ in 0..200 {
        let a = (2.0 * scene.area() / (3f64.sqrt() * wanted)).sqrt();
        let ny = ((ly / (0.5 * 3f64.sqrt() * a) / 2.0).round() as usize * 2).max(2);
        let nx = ((wanted / ny as f64).ceil() as usize).max(1);
        let (ax, ay) = (lx / nx as f64, ly / ny as f64);
        let dmin = ax.min((0.25 * ax * ax + ay * ay).sqrt());
        if dmin < 1.0 + LATTICE_GAP {
            return Err(fail());
        }
        let mut sites: Vec<Vec2> = (0..ny)
            .flat_map(|j| {
                (0..nx).map(move |i| {
                    let shift = if j % 2 == 1 { 0.5 * ax } else { 0.0 };
                    Vec2::new(((i as f64 + 0.25) * ax + shift) % lx, (j as f64 + 0.5) * ay)
                })
            })
            .filter(|&p| clear_of_intruders(p, scene))
            .collect();
        if sites.len() < scene.grains {
            wanted *= 1.01;
            continue;
        }
        // Partial Fisher–Yates: a uniformly random subset of N sites.
        for k in 0..scene.grains {
            let pick = rng.random_range(k..sites.len());
            sites.swap(k, pick);
        }
        sites.truncate(scene.grains);
        return Ok(sites);
    }
    Err(fail())
}

/// Maxwellian velocities at temperature `t` (m = 1), zero total momentum,
/// rescaled so the kinetic energy is exactly N t.
fn maxwellian(n: usize, t: f64, rng: &mut ChaCha8Rng) -> Vec<Vec2> {
    let mut v: Vec<Vec2> = (0..n)
        .map(|_| {
            let (a, b) = box_muller(1.0 - rng.random::<f64>(), rng.random::<f64>());
            Vec2::new(a, b)
        })
        .collect();
    let mean = v.iter().fold(Vec2::ZERO, |s, &x| s + x) * (1.0 / n as f64);
    v.iter_mut().for_each(|x| *x -= mean);
    let ke: f64 = v.iter().map(|x| 0.5 * x.norm2()).sum();
    if ke > 0.0 {
        let s = (n as f64 * t / ke).sqrt();
        v.iter_mut().for_each(|x| *x = *x * s);
    }
    v
}
