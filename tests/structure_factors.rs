//! Measured structure factors (`observe.structure`) against numbers that
//! do not come from the sampler: the elastic hard-disk gas's equilibrium
//! values (Henderson's equation of state for S_nn(k → 0), equipartition
//! for S_ll, S_tt and S_TT, independence of positions and velocities for
//! S_nT), and the k⁻² growth of S_tt in a driven box (van Noije, Ernst,
//! Trizac and Pagonabarraga, Phys. Rev. E 59, 4326 (1999)).

mod common;

use casimir::observe::structure::StructureShell;
use casimir::simulation::{self, RunOptions};
use casimir::theory::eos;

/// Inverse-variance weighted mean of `v` with errors `e`, its error, and
/// χ²/n of `v` about `target`.
fn weighted(v: &[f64], e: &[f64], target: f64) -> (f64, f64, f64) {
    let w: Vec<f64> = e.iter().map(|x| 1.0 / (x * x)).collect();
    let sw: f64 = w.iter().sum();
    let mean = w.iter().zip(v).map(|(a, b)| a * b).sum::<f64>() / sw;
    let chi2 = w
        .iter()
        .zip(v)
        .map(|(a, b)| a * (b - target).powi(2))
        .sum::<f64>()
        / v.len() as f64;
    (mean, 1.0 / sw.sqrt(), chi2)
}

/// Weighted least squares y = a + b x: (a, σ_a, b, σ_b, χ²/dof).
fn line_fit(x: &[f64], y: &[f64], e: &[f64]) -> (f64, f64, f64, f64, f64) {
    let w: Vec<f64> = e.iter().map(|v| 1.0 / (v * v)).collect();
    let s: f64 = w.iter().sum();
    let sx: f64 = w.iter().zip(x).map(|(a, b)| a * b).sum();
    let sxx: f64 = w.iter().zip(x).map(|(a, b)| a * b * b).sum();
    let sy: f64 = w.iter().zip(y).map(|(a, b)| a * b).sum();
    let sxy: f64 = w
        .iter()
        .zip(x.iter().zip(y))
        .map(|(a, (b, c))| a * b * c)
        .sum();
    let d = s * sxx - sx * sx;
    let (a, b) = ((sxx * sy - sx * sxy) / d, (s * sxy - sx * sy) / d);
    let chi2: f64 = w
        .iter()
        .zip(x.iter().zip(y))
        .map(|(wi, (xi, yi))| wi * (yi - a - b * xi).powi(2))
        .sum();
    (
        a,
        (sxx / d).sqrt(),
        b,
        (s / d).sqrt(),
        chi2 / (x.len() - 2) as f64,
    )
}

fn column(shells: &[StructureShell], q: usize) -> (Vec<f64>, Vec<f64>) {
    (
        shells.iter().map(|s| s.values[q].mean).collect(),
        shells.iter().map(|s| s.values[q].stderr).collect(),
    )
}

/// The elastic gas (n = 0.366 d⁻², L = 40 d, 585 grains, 2000 t0 sampled
/// every 1 t0 up to k = 1 d⁻¹, 20 shells; about 1 s on one core).
///
/// - S_nn(k) = a + b k² over the shells (the next term of an analytic S(k)
///   of a fluid with short-range correlations), a against Henderson's
///   n T/(∂p/∂n)_T = n/H1(n) = 0.1007 d⁻²: within 3 σ_a of the fit plus 1%
///   (the accuracy of Henderson's equation of state, within a few tenths
///   of a per cent of simulated hard-disk pressures at φ = 0.29, in its
///   density derivative).
/// - S_ll = S_tt = T/(m n) and S_TT = T²/n (velocities Maxwellian and
///   independent of positions in equilibrium; T the run's measured
///   temperature) and S_nT = 0: χ²/shell below 2.5 (block errors of single
///   shells are themselves uncertain by ~20%, and a shell's may lack a
///   plateau), and the weighted mean over shells within 3 standard errors
///   of the value. That error adds to the shells' (taken as independent)
///   the part they share: every shell's value at large k is the sample's
///   variance of one particle quantity (ε = m v²/2 for S_TT, a velocity
///   component for S_ll and S_tt), whose estimate from N particles scatters
///   by √(8/N) (exponential ε) or √(2/N) (Gaussian component) relatively,
///   over M samples (about independent at 1 t0, three collision times
///   apart) by that over √M.
#[test]
fn elastic_gas_has_the_equilibrium_structure_factors() {
    let scene = common::preset(
        "elastic-disks",
        &[
            "box.size=40",
            "run.duration=2000",
            "observe.structure.every=1",
            "observe.structure.kmax=1.0",
        ],
    );
    let out = common::run(&scene);
    let t = out.recorder.observables().temperature;
    let n = scene.density;
    let shells = out.samplers.structure.as_ref().unwrap().results();
    assert_eq!(shells.len(), 20);
    assert!((shells[0].k - std::f64::consts::TAU / 40.0).abs() < 1e-12);

    let k2: Vec<f64> = shells.iter().map(|s| s.k * s.k).collect();
    let (nn, enn) = column(&shells, 0);
    let (a, sa, b, _, chi2) = line_fit(&k2, &nn, &enn);
    let henderson = n * t / eos::pressure_dn(n, t);
    eprintln!(
        "S_nn(0) = {a:.5} ± {sa:.5} d⁻² (slope {b:.4} d⁻⁴, χ²/dof {chi2:.2}), Henderson {henderson:.5}"
    );
    assert!((a - henderson).abs() < 3.0 * sa + 0.01 * henderson);
    assert!(chi2 < 2.5, "χ²/dof {chi2}");

    let nm = scene.grains as f64 * out.samplers.structure.as_ref().unwrap().samples() as f64;
    for (q, name, value, shared) in [
        (1, "S_nT", 0.0, 0.0),
        (2, "S_TT", t * t / n, (8.0 / nm).sqrt()),
        (3, "S_ll", t / n, (2.0 / nm).sqrt()),
        (4, "S_tt", t / n, (2.0 / nm).sqrt()),
    ] {
        let (v, e) = column(&shells, q);
        let (mean, err, chi2) = weighted(&v, &e, value);
        let err = err.hypot(shared * value);
        eprintln!("{name}: {mean:.5} ± {err:.5}, equilibrium {value:.5}, χ²/shell {chi2:.2}");
        assert!((mean - value).abs() < 3.0 * err, "{name}");
        assert!(chi2 < 2.5, "{name}: χ²/shell {chi2}");
    }
}

/// The driven box of paper-l60 without intruders (`driven-bulk`, L = 60 d,
/// 1318 grains, α = 0.8), 2·10⁴ t0 sampled every 2 t0 up to k = 0.6 d⁻¹:
/// S_tt(k) − T/(m n) (the theory's S_tt = S⁰_tt/k² + T0/n0, the second
/// term the local, equipartition part) against k on the shells up to
/// k = 0.45 d⁻¹ follows a power law of exponent −2 within 3 standard
/// errors of the fitted exponent plus 0.15 (the finite-k corrections of
/// the transport coefficients, absent from the theory, a few per cent over
/// this range of k). The prefactor k² (S_tt − T/n) is printed beside
/// S⁰_tt = Γ/(2η) with Enskog's η.
#[test]
#[ignore = "long: driven-bulk for 2·10⁴ t0, about 3 minutes on one core"]
fn driven_box_transverse_structure_grows_like_k_minus_2() {
    let scene = common::preset(
        "driven-bulk",
        &[
            "run.duration=20000",
            "observe.structure.every=2",
            "observe.structure.kmax=0.6",
        ],
    );
    let out = common::run(&scene);
    let t = out.recorder.observables().temperature;
    let n = scene.density;
    let shells: Vec<StructureShell> = out
        .samplers
        .structure
        .as_ref()
        .unwrap()
        .results()
        .into_iter()
        .filter(|s| s.k <= 0.45)
        .collect();
    let local = t / n;
    let x: Vec<f64> = shells.iter().map(|s| s.k.ln()).collect();
    let y: Vec<f64> = shells
        .iter()
        .map(|s| (s.values[4].mean - local).ln())
        .collect();
    let e: Vec<f64> = shells
        .iter()
        .map(|s| s.values[4].stderr / (s.values[4].mean - local))
        .collect();
    assert!(shells.iter().all(|s| s.values[4].mean > local));
    let (_, _, slope, s_slope, chi2) = line_fit(&x, &y, &e);
    let h = casimir::theory::hydro::Hydrodynamics::new(
        casimir::theory::meanfield::HomogeneousState::driven(n, scene.restitution, 1.0),
    );
    // The prefactor with the exponent held at −2: k² (S_tt − T/n) averaged
    // over the shells.
    let pre: Vec<f64> = shells
        .iter()
        .map(|s| s.k * s.k * (s.values[4].mean - local))
        .collect();
    let pre_err: Vec<f64> = shells
        .iter()
        .map(|s| s.k * s.k * s.values[4].stderr)
        .collect();
    let (prefactor, prefactor_err, _) = weighted(&pre, &pre_err, 0.0);
    eprintln!(
        "S_tt − T/n ∝ k^{slope:.3} ± {s_slope:.3} (χ²/dof {chi2:.2}) over {} shells; \
         k² (S_tt − T/n) = {prefactor:.4} ± {prefactor_err:.4} e0/m, Γ/(2η) = {:.4}",
        shells.len(),
        h.prefactors().trans
    );
    for s in &shells {
        eprintln!(
            "k = {:.4}: k² S_tt = {:.4} ± {:.4}",
            s.k,
            s.k * s.k * s.values[4].mean,
            s.k * s.k * s.values[4].stderr
        );
    }
    assert!(
        (slope + 2.0).abs() < 3.0 * s_slope + 0.15,
        "exponent {slope} ± {s_slope}"
    );
}

/// The GPU engine feeds the same observable: an elastic gas (L = 20 d,
/// n = 0.366 d⁻², 146 grains, 30 t0 up to k = 3 d⁻¹, sampled at each of
/// the 30 interval ends of 1 t0) has S_ll = S_tt = T/(m n) within 3 standard errors of
/// the weighted mean over shells, the error including the part the shells
/// share, √(2/(N M)) relatively (see the elastic test above). Skipped
/// without an adapter.
#[test]
fn gpu_engine_feeds_the_structure_factors() {
    let Some(ctx) = common::gpu::device() else {
        return;
    };
    let scene = common::gpu::elastic(
        20.0,
        0.366,
        &[
            "run.duration=30",
            "observe.structure.every=1",
            "observe.structure.kmax=3",
        ],
    );
    let mut e = common::gpu::engine(&ctx, &scene);
    let out = simulation::run(&scene, &mut e, &RunOptions::default()).unwrap();
    let t = out.recorder.observables().temperature;
    let shells = out.samplers.structure.as_ref().unwrap().results();
    assert_eq!(out.samplers.structure.as_ref().unwrap().samples(), 30);
    for (q, name) in [(3, "S_ll"), (4, "S_tt")] {
        let (v, err) = column(&shells, q);
        let value = t / scene.density;
        let (mean, se, _) = weighted(&v, &err, value);
        let se = se.hypot(value * (2.0 / (scene.grains as f64 * 30.0)).sqrt());
        eprintln!("GPU {name}: {mean:.4} ± {se:.4}, T/n = {value:.4}");
        assert!((mean - t / scene.density).abs() < 3.0 * se, "{name}");
    }
}
