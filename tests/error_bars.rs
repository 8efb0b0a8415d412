//! Error bars that mean what they say: over independent seeds, the spread
//! of a run's mean agrees with the standard error the run reports for it
//! (block averaging, Flyvbjerg and Petersen, J. Chem. Phys. 91, 461
//! (1989); docs/model.md section 3).

mod common;

use casimir::scene::Scene;

/// A small driven box with intruders (L = 20, n = 0.366, α = 0.8, Γ = 1,
/// τ = 0.1, D = 4 at R = 8, 137 grains), windows of 2 t0.
fn pair() -> String {
    common::scenes::driven_pair("[run]\nduration = 128.0\nequilibration = 20.0\nwindow = 2.0\n")
}

/// The same gas in a box of L = 10 without intruders (37 grains).
fn small() -> String {
    common::scenes::driven(10.0, "[run]\nduration = 512.0\nequilibration = 20.0\n")
}

/// Per seed: (mean F12, its reported error, plateau) where the scene has
/// windows, and (mean T, its error, plateau). Seeds run on two threads.
type Means = (Option<(f64, f64, bool)>, (f64, f64, bool));

fn run_seeds(text: &str, seeds: u64, sets: &[&str]) -> Vec<Means> {
    let scenes: Vec<Scene> = (1..=seeds)
        .map(|seed| {
            let mut all = sets.to_vec();
            let s = format!("run.seed={seed}");
            all.push(&s);
            common::scene_text(text, &all)
        })
        .collect();
    let run = |s: &Scene| -> Means {
        let o = common::run(s).recorder.observables();
        (
            o.force.map(|f| (f.mean, f.stderr, f.plateau)),
            (
                o.temperature,
                o.stderr.temperature,
                o.stderr.reliable("temperature"),
            ),
        )
    };
    let (a, b) = scenes.split_at(scenes.len() / 2);
    std::thread::scope(|sc| {
        let h = sc.spawn(|| a.iter().map(run).collect::<Vec<_>>());
        let mut out: Vec<Means> = b.iter().map(run).collect();
        let mut first = h.join().unwrap();
        first.append(&mut out);
        first
    })
}

/// (spread of the means over seeds, rms of the reported errors, ratio,
/// seeds whose error reached a plateau).
fn calibration(v: &[(f64, f64, bool)]) -> (f64, f64, f64, usize) {
    let k = v.len() as f64;
    let mean = v.iter().map(|x| x.0).sum::<f64>() / k;
    let spread = (v.iter().map(|x| (x.0 - mean).powi(2)).sum::<f64>() / (k - 1.0)).sqrt();
    let reported = (v.iter().map(|x| x.1 * x.1).sum::<f64>() / k).sqrt();
    let plateaus = v.iter().filter(|x| x.2).count();
    (spread, reported, spread / reported, plateaus)
}

/// For K seeds the sample standard deviation of their means has relative
/// uncertainty 1/√(2(K − 1)) (the reported errors, averaged over K runs,
/// add a little); the ratio spread/reported must be 1 within 3 of that.
fn check(what: &str, v: &[(f64, f64, bool)]) {
    let (spread, reported, ratio, plateaus) = calibration(v);
    let k = v.len() as f64;
    let tol = 3.0 / (2.0 * (k - 1.0)).sqrt();
    eprintln!(
        "{what}: {} seeds, spread of the means {spread:.5}, rms reported error \
         {reported:.5}, ratio {ratio:.3} (tolerance ±{tol:.3}); plateau in {plateaus}",
        v.len()
    );
    assert!(
        (ratio - 1.0).abs() < tol,
        "{what}: spread/reported = {ratio}"
    );
}

fn forces(v: &[Means]) -> Vec<(f64, f64, bool)> {
    v.iter().map(|x| x.0.unwrap()).collect()
}

fn temperatures(v: &[Means]) -> Vec<(f64, f64, bool)> {
    v.iter().map(|x| x.1).collect()
}

/// 24 seeds (the ratio is uncertain by 1/√46 = 15%, tolerance 44%):
/// F12 of the pair scene over 128 t0 (64 windows of 2 t0, nearly
/// uncorrelated from one to the next; measured ratio 0.71), and T of the
/// small box over 512 t0 (512 intervals of 1 t0; measured 1.21). T relaxes
/// over about 1/ζ ≈ 2 t0 and its block errors reach their asymptote only at
/// blocks of about 16 t0: the naive error (the first level) gives a ratio
/// of 1.96, which this test catches. The plateau rule needs 32 blocks, so
/// T's error is right only for runs of 512 intervals or more: on the pair
/// scene the ratio is 1.43 at 128 t0 (24 seeds) and 1.16 ± 0.05 at 512 t0
/// (200 seeds), with the plateau flag set in 21 of 24 and 197 of 200 runs,
/// which is why T is checked on its own longer runs of the cheaper box.
#[test]
fn reported_errors_match_the_spread_over_independent_seeds() {
    check("F12 (e0/d)", &forces(&run_seeds(&pair(), 24, &[])));
    check("T (e0)", &temperatures(&run_seeds(&small(), 24, &[])));
}

/// Long version, 200 seeds per case (the ratio uncertain by 5%, tolerance
/// 15%; 100 seeds for the last, 21%), about five minutes. Measured: F12 of
/// the pair scene 0.934 ± 0.047 over 128 t0 and 0.988 ± 0.050 over 512 t0;
/// T of the small box 1.046 ± 0.052 over 512 t0; T of the pair scene
/// 1.026 ± 0.073 over 2048 t0, where its blocks reach the asymptote.
///
/// It also draws the calibration figure, spread/reported against the run's
/// length for F12 and T of the pair scene and T of the small box (the pair
/// scene's T at 128 and 512 t0, where its blocks have not reached their
/// asymptote, shown and not asserted), into
/// `target/tmp/error-bars.{csv,svg,png}` (docs/figures/error-bars.png).
#[test]
#[ignore = "long: 700 runs of 128 to 2048 t0, about five minutes"]
fn reported_errors_match_the_spread_over_many_independent_seeds() {
    let short = run_seeds(&pair(), 200, &[]);
    check("F12, 128 t0 (e0/d)", &forces(&short));
    let long = run_seeds(&pair(), 200, &["run.duration=512"]);
    check("F12, 512 t0 (e0/d)", &forces(&long));
    let small = run_seeds(&small(), 200, &[]);
    check("T, small box, 512 t0 (e0)", &temperatures(&small));
    let longer = run_seeds(&pair(), 100, &["run.duration=2048"]);
    check("T, 2048 t0 (e0)", &temperatures(&longer));

    let pair = [(128.0, &short), (512.0, &long), (2048.0, &longer)];
    let cases: Vec<Case> = vec![
        (
            "F12, pair scene (L = 20, 137 grains)",
            pair.iter().map(|(t, v)| (*t, forces(v))).collect(),
        ),
        (
            "T, pair scene",
            pair.iter().map(|(t, v)| (*t, temperatures(v))).collect(),
        ),
        (
            "T, small box (L = 10, 37 grains)",
            vec![(512.0, temperatures(&small))],
        ),
    ];
    calibration_figure(&cases);
}

/// One curve of the calibration figure: its name and, per run length (t0),
/// each seed's (mean, reported error, plateau).
type Case<'a> = (&'a str, Vec<(f64, Vec<(f64, f64, bool)>)>);

/// Writes the calibration points (CSV) and the figure: spread/reported
/// with the 1/√(2(K − 1)) uncertainty of a K-seed spread, against the run's
/// length.
fn calibration_figure(cases: &[Case]) {
    use casimir::output::figure::{self, Series};
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"));
    let mut csv = String::from(
        "quantity,duration_t0,seeds,spread,rms_reported,ratio,ratio_stderr,plateaus\n",
    );
    let mut series = Vec::new();
    for (i, (name, points)) in cases.iter().enumerate() {
        let mut pts = Vec::new();
        let mut err = Vec::new();
        for (t, v) in points {
            let (spread, reported, ratio, plateaus) = calibration(v);
            let e = ratio / (2.0 * (v.len() as f64 - 1.0)).sqrt();
            csv += &format!(
                "{name},{t},{},{spread},{reported},{ratio},{e},{plateaus}\n",
                v.len()
            );
            pts.push((*t, ratio));
            err.push(e);
        }
        series.push(Series::new(*name, pts).with_errors(err).colour(i).markers());
    }
    series.push(
        Series::new("1: errors as reported", vec![(100.0, 1.0), (2600.0, 1.0)])
            .dashed()
            .colour(7),
    );
    std::fs::write(dir.join("error-bars.csv"), csv).unwrap();
    figure::Plot::new(
        "Spread of run means over seeds / reported standard error",
        "run length (t0)",
        "spread over seeds / rms reported error",
    )
    .log(true, false)
    .draw(&dir.join("error-bars.svg"), &series)
    .unwrap();
    eprintln!(
        "calibration figure: {}",
        dir.join("error-bars.png").display()
    );
}
