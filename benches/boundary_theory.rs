//! Criterion benches of the boundary theory's grid integrator: one Heun
//! step of the bath's part of the momentum balance (linear and with the
//! flow's self-advection) and of the internal noise's part, on the
//! L = 60 d box with the intruders R = 12 d apart at h = 1 and 0.5 d.

use casimir::theory::boundary::Wall;
use casimir::theory::boundary::grid::{Grid, Obstacle};
use casimir::theory::boundary::langevin::{Coefficients, Integrator};
use casimir::theory::hydro::Hydrodynamics;
use casimir::theory::meanfield::HomogeneousState;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};

fn benches(c: &mut Criterion) {
    let hydro = Hydrodynamics::new(HomogeneousState::driven(0.366, 0.8, 1.0));
    let (l, r, radius) = (60.0, 12.0, 4.5);
    let discs = [-0.5, 0.5].map(|s| Obstacle::Disc {
        x: 0.5 * l + s * r,
        y: 0.5 * l,
        radius,
    });
    let coef = Coefficients::of(&hydro, Wall::Slip);
    let parts = [
        ("bath", coef.noise.part(true), false),
        ("bath_advected", coef.noise.part(true), true),
        ("internal", coef.noise.part(false), false),
    ];
    for h in [1.0, 0.5] {
        let grid = Grid::new(l, l, h, &discs).unwrap();
        let mut group = c.benchmark_group(format!("langevin_l60_h{h}"));
        group.throughput(Throughput::Elements(grid.cells() as u64));
        group.sample_size(20);
        for (name, noise, advect) in parts {
            let coef = Coefficients { noise, ..coef };
            let dt = coef.stable_time_step(h);
            let it = Integrator::new(grid.clone(), coef, dt, 2026, 0);
            let mut it = if advect { it.with_advection() } else { it };
            for _ in 0..200 {
                it.step();
            }
            group.bench_function(name, |b| b.iter(|| it.step()));
        }
        group.finish();
    }
}

criterion_group!(boundary_theory, benches);
criterion_main!(boundary_theory);
