//! Ctrl-C: a run stopped by SIGINT still writes everything it measured,
//! marked incomplete.

#[cfg(unix)]
#[test]
fn interrupted_run_writes_partial_results_marked_incomplete() {
    use std::process::{Command, Stdio};
    use std::time::{Duration, Instant};
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let mut child = Command::new(env!("CARGO_BIN_EXE_casimir"))
        .args(["run", "--preset", "paper-l60", "--quiet", "--out"])
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Long enough to finish equilibration (100 t0) and some windows.
    std::thread::sleep(Duration::from_millis(2500));
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let start = Instant::now();
    let status = child.wait().unwrap();
    assert!(status.success(), "exit {status:?}");
    assert!(
        start.elapsed() < Duration::from_secs(20),
        "did not stop promptly"
    );
    let text = std::fs::read_to_string(out.join("summary.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["complete"], false);
    let measured = v["duration"].as_f64().unwrap();
    assert!(measured < v["duration_planned"].as_f64().unwrap());
    assert!(out.join("force.csv").exists() && out.join("scene.toml").exists());
}
