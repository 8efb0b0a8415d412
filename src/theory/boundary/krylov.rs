//! The steady solves' linear algebra: J y = −s on the matrix-free drift J
//! of [`super::operator`], forward or transposed.
//!
//! BiCGSTAB is cheap per step (two applications of J, six vectors) and
//! reaches every solve of the force table. On some cut-cell layouts it
//! does not: the free-slip pair at L = 80 d, h = 1 d breaks down at
//! R = 29 d (its iterate grows without bound) and stalls at a residual of
//! 2·10⁻³ at R = 30 d. Restarted GMRES minimises the residual over each
//! Krylov space, so its residual never grows; it costs more per step (the
//! basis is orthogonalised) and memory (its basis), so it is the fallback
//! and every solve that BiCGSTAB reaches keeps its value bit for bit.

use super::grid::Grid;
use super::operator::{Fields, Operator, Scratch, drift};

/// J y = −s for the drift `op` to a residual of `tolerance` times |s|,
/// from `guess` (zero without one): BiCGSTAB first, restarted GMRES when
/// BiCGSTAB does not reach the tolerance in `max_iterations`. Errs with
/// the relative residual GMRES reached in its own `max_iterations`. In a
/// fixed-point iteration whose sources converge, the last step's answer
/// starts the next solve with a residual as small as the change of the
/// source, so fewer steps reach the same tolerance; the tolerance stays
/// relative to |s|, so the answer is the same within it.
pub fn solve(
    grid: &Grid,
    op: &Operator,
    source: &Fields,
    guess: Option<&Fields>,
    tolerance: f64,
    max_iterations: usize,
) -> std::result::Result<Fields, f64> {
    bicgstab(grid, op, source, guess, tolerance, max_iterations)
        .or_else(|_| gmres(grid, op, source, guess, tolerance, max_iterations))
}

/// `guess`, or zero fields for `grid`.
fn start(grid: &Grid, guess: Option<&Fields>) -> Fields {
    guess
        .cloned()
        .unwrap_or_else(|| Fields::zeros(grid.cells()))
}

/// J y = −s for the drift `op` (forward or transposed) by BiCGSTAB, to a
/// residual of `tolerance` times |s|; the relative residual reached when
/// `max_iterations` run out.
pub(super) fn bicgstab(
    grid: &Grid,
    op: &Operator,
    source: &Fields,
    guess: Option<&Fields>,
    tolerance: f64,
    max_iterations: usize,
) -> std::result::Result<Fields, f64> {
    let cells = grid.cells();
    let mut scratch = Scratch::new(cells);
    let mut apply = |v: &Fields, out: &mut Fields| drift(grid, op, v, out, &mut scratch);
    let b = source.scaled(-1.0);
    let target = tolerance * b.dot(&b).sqrt();
    let mut x = start(grid, guess);
    let mut r = b.clone();
    let mut v = Fields::zeros(cells);
    let mut p = Fields::zeros(cells);
    let mut t = Fields::zeros(cells);
    let mut iterations = 0;
    // BiCGSTAB can break down (ρ or ω → 0) before it converges, and its
    // recursive residual drifts from the true one: it restarts from the
    // present iterate with the true residual, which alone decides.
    while iterations < max_iterations {
        apply(&x, &mut t);
        r.clone_from(&b);
        r.axpy(-1.0, &t);
        if r.dot(&r).sqrt() <= target {
            return Ok(x);
        }
        let r0 = r.clone();
        let (mut rho, mut alpha, mut omega) = (1.0, 1.0, 1.0);
        v.parts_mut().into_iter().for_each(|f| f.fill(0.0));
        p.parts_mut().into_iter().for_each(|f| f.fill(0.0));
        while iterations < max_iterations {
            iterations += 1;
            let rho_next = r0.dot(&r);
            let beta = (rho_next / rho) * (alpha / omega);
            rho = rho_next;
            // p = r + β (p − ω v)
            p.combine(|p, r, v| r + beta * (p - omega * v), &r, &v);
            apply(&p, &mut v);
            alpha = rho / r0.dot(&v);
            if !(alpha.is_finite() && beta.is_finite()) {
                break;
            }
            // s = r − α v (kept in r)
            r.axpy(-alpha, &v);
            x.axpy(alpha, &p);
            if r.dot(&r).sqrt() <= target {
                break;
            }
            apply(&r, &mut t);
            omega = t.dot(&r) / t.dot(&t);
            if !(omega.is_finite() && omega != 0.0) {
                break;
            }
            x.axpy(omega, &r);
            r.axpy(-omega, &t);
            if r.dot(&r).sqrt() <= target {
                break;
            }
        }
    }
    Err(r.dot(&r).sqrt() / b.dot(&b).sqrt())
}

/// The Krylov space's size between GMRES restarts. J's slowest modes
/// need a large one: at L = 80 d, R = 29 d (free slip) GMRES(60) gains a
/// factor of 0.64 every 600 steps and has 1.5·10⁻⁷ after 20 000, while
/// GMRES(200) reaches 10⁻⁹ in 4 800. The basis is 200 copies of the
/// fields (40 MB at L = 80 d, h = 1 d).
const RESTART: usize = 200;

/// J y = −s for the drift `op` by GMRES restarted every [`RESTART`] steps
/// (Saad and Schultz, SIAM J. Sci. Stat. Comput. 7, 856 (1986)): Arnoldi
/// with modified Gram–Schmidt, run twice so that the 200 vectors stay
/// orthogonal to round-off ("twice is enough", Giraud et al., Numer.
/// Math. 101, 87 (2005)), and Givens rotations for the least-squares
/// problem. Each restart starts from the true residual, which alone
/// decides. The relative residual reached when `max_iterations` run out.
pub(super) fn gmres(
    grid: &Grid,
    op: &Operator,
    source: &Fields,
    guess: Option<&Fields>,
    tolerance: f64,
    max_iterations: usize,
) -> std::result::Result<Fields, f64> {
    let cells = grid.cells();
    let mut scratch = Scratch::new(cells);
    let b = source.scaled(-1.0);
    let norm_b = b.dot(&b).sqrt();
    let target = tolerance * norm_b;
    let mut x = start(grid, guess);
    let mut w = Fields::zeros(cells);
    let mut iterations = 0;
    loop {
        drift(grid, op, &x, &mut w, &mut scratch);
        let mut r = b.clone();
        r.axpy(-1.0, &w);
        let beta = r.dot(&r).sqrt();
        if beta <= target {
            return Ok(x);
        }
        if iterations >= max_iterations {
            return Err(beta / norm_b);
        }
        let mut basis = vec![r.scaled(1.0 / beta)];
        // The rotated Hessenberg matrix by columns (upper triangular), the
        // rotations, and the rotated right-hand side β e1.
        let mut columns: Vec<Vec<f64>> = Vec::with_capacity(RESTART);
        let mut cos: Vec<f64> = Vec::with_capacity(RESTART);
        let mut sin: Vec<f64> = Vec::with_capacity(RESTART);
        let mut g = vec![beta];
        for j in 0..RESTART {
            if iterations >= max_iterations {
                break;
            }
            iterations += 1;
            drift(grid, op, &basis[j], &mut w, &mut scratch);
            let mut column = vec![0.0; j + 2];
            for _ in 0..2 {
                for (c, v) in column.iter_mut().zip(&basis) {
                    let proj = w.dot(v);
                    *c += proj;
                    w.axpy(-proj, v);
                }
            }
            let norm = w.dot(&w).sqrt();
            column[j + 1] = norm;
            for i in 0..j {
                let (a, b) = (column[i], column[i + 1]);
                column[i] = cos[i] * a + sin[i] * b;
                column[i + 1] = -sin[i] * a + cos[i] * b;
            }
            let d = column[j].hypot(column[j + 1]);
            let (c, s) = if d > 0.0 {
                (column[j] / d, column[j + 1] / d)
            } else {
                (1.0, 0.0)
            };
            column[j] = d;
            column[j + 1] = 0.0;
            cos.push(c);
            sin.push(s);
            g.push(-s * g[j]);
            g[j] *= c;
            columns.push(column);
            // A zero new direction: the Krylov space holds the solution.
            if norm == 0.0 || g[j + 1].abs() <= target {
                break;
            }
            basis.push(w.scaled(1.0 / norm));
        }
        // Back substitution in the triangular system, then the update.
        let k = columns.len();
        let mut y = vec![0.0; k];
        for i in (0..k).rev() {
            let rest: f64 = (i + 1..k).map(|l| columns[l][i] * y[l]).sum();
            y[i] = if columns[i][i] != 0.0 {
                (g[i] - rest) / columns[i][i]
            } else {
                0.0
            };
        }
        for (yi, v) in y.iter().zip(&basis) {
            x.axpy(*yi, v);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::theory::boundary::langevin::{Coefficients, Wall};
    use crate::theory::boundary::{Setup, Shape};
    use crate::theory::hydro::Hydrodynamics;
    use crate::theory::meanfield::HomogeneousState;

    /// The drag problem of `theory::boundary::drift`: the force table's
    /// free-slip pair (D = 8 d, cut cells, h = 1 d) in an L box pushed by a
    /// unit acceleration along x, √a on each u_x face.
    fn drag_problem(l: f64, r: f64) -> (Grid, Operator, Fields) {
        let hydro = Hydrodynamics::new(HomogeneousState::driven(0.366, 0.8, 1.0));
        let setup = Setup {
            box_size: l,
            diameter: 8.0,
            separation: r,
            shape: Shape::Discs,
        };
        let grid =
            Grid::with_boundary(l, l, 1.0, &setup.obstacles(), Wall::FreeSlip.boundary()).unwrap();
        let op = Operator::forward(&Coefficients::of(&hydro, Wall::FreeSlip));
        let mut source = Fields::zeros(grid.cells());
        for (s, a) in source.ux.iter_mut().zip(&grid.aperture_x) {
            *s = a.sqrt();
        }
        (grid, op, source)
    }

    /// |J x + s| / |s|, applied afresh.
    fn residual(grid: &Grid, op: &Operator, source: &Fields, x: &Fields) -> f64 {
        let mut jx = Fields::zeros(grid.cells());
        drift(grid, op, x, &mut jx, &mut Scratch::new(grid.cells()));
        jx.axpy(1.0, source);
        (jx.dot(&jx) / source.dot(source)).sqrt()
    }

    /// The mean velocity Σ√a w / Σa along x of a solved drag problem: the
    /// number the drag is read from.
    fn mean_velocity(grid: &Grid, x: &Fields) -> f64 {
        let a = &grid.aperture_x;
        a.iter().zip(&x.ux).map(|(a, w)| a.sqrt() * w).sum::<f64>() / a.iter().sum::<f64>()
    }

    /// Two different Krylov methods on the same drag problem (L = 60 d,
    /// R = 12 d), each to 10⁻⁹: both meet the residual when it is checked
    /// afresh, and the mean velocities they give agree to 10⁻⁷. A wrong
    /// rotation or back substitution in GMRES fails it.
    #[test]
    fn gmres_and_bicgstab_give_the_same_steady_flow() {
        let (grid, op, source) = drag_problem(60.0, 12.0);
        let tol = 1e-9;
        let by_bicgstab = bicgstab(&grid, &op, &source, None, tol, 20_000).unwrap();
        let by_gmres = gmres(&grid, &op, &source, None, tol, 20_000).unwrap();
        for x in [&by_bicgstab, &by_gmres] {
            assert!(residual(&grid, &op, &source, x) <= 1.01 * tol);
        }
        let (u_b, u_g) = (
            mean_velocity(&grid, &by_bicgstab),
            mean_velocity(&grid, &by_gmres),
        );
        assert!((u_b - u_g).abs() <= 1e-7 * u_b.abs(), "{u_b} against {u_g}");
    }

    /// A solve started from an answer that meets the tolerance already
    /// returns it as it is, and one started from a perturbed answer meets
    /// the tolerance afresh and gives the cold solve's mean velocity to
    /// 10⁻⁷, by either method: the guess is where the iteration starts,
    /// not a bias of where it ends. (L = 60 d, R = 12 d, as above.)
    #[test]
    fn a_warm_started_solve_meets_the_cold_solves_tolerance_and_answer() {
        let (grid, op, source) = drag_problem(60.0, 12.0);
        let tol = 1e-9;
        let cold = solve(&grid, &op, &source, None, tol, 20_000).unwrap();
        let again = solve(&grid, &op, &source, Some(&cold), tol, 20_000).unwrap();
        assert_eq!(
            again, cold,
            "a guess that meets the tolerance is the answer"
        );
        let mut perturbed = cold.scaled(1.05);
        perturbed.axpy(1e-3, &source);
        let u = mean_velocity(&grid, &cold);
        for method in [bicgstab, gmres] {
            let x = method(&grid, &op, &source, Some(&perturbed), tol, 20_000).unwrap();
            assert!(residual(&grid, &op, &source, &x) <= 1.01 * tol);
            let w = mean_velocity(&grid, &x);
            assert!((w - u).abs() <= 1e-7 * u.abs(), "{w} against {u}");
        }
    }

    /// The free-slip pair at L = 80 d, R = 29 d, where BiCGSTAB's iterate
    /// grows without bound: the solve still meets its residual, checked
    /// afresh, through GMRES. Its mean velocity lies within 5% of the mean
    /// of the neighbouring separations' (R = 28 and 31 d, which BiCGSTAB
    /// solves; the drag varies by 4% between them and, from the cut cells'
    /// placement on the grid, by up to 2% between neighbours).
    #[test]
    fn the_steady_solve_meets_its_tolerance_where_bicgstab_breaks_down() {
        let tol = 1e-9;
        let (grid, op, source) = drag_problem(80.0, 29.0);
        assert!(
            bicgstab(&grid, &op, &source, None, tol, 20_000).is_err(),
            "BiCGSTAB now solves the case this test is built on: pick another"
        );
        let x = solve(&grid, &op, &source, None, tol, 20_000).unwrap();
        assert!(residual(&grid, &op, &source, &x) <= 1.01 * tol);
        let u = mean_velocity(&grid, &x);
        let neighbours: Vec<f64> = [28.0, 31.0]
            .iter()
            .map(|&r| {
                let (g, o, s) = drag_problem(80.0, r);
                mean_velocity(&g, &bicgstab(&g, &o, &s, None, tol, 20_000).unwrap())
            })
            .collect();
        let mean = 0.5 * (neighbours[0] + neighbours[1]);
        assert!(
            (u / mean - 1.0).abs() < 0.05,
            "R = 29 d: {u} against the neighbours' {neighbours:?}"
        );
    }
}
