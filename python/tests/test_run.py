"""casimir.run: the same outputs as `casimir run`, the documented arrays,
load, the GIL released while the engine runs, Ctrl-C, and bad input."""

from __future__ import annotations

import _thread
import gc
import json
import signal
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import SMALL, Cli, cli_sets, small, without_wall_clock

import casimir
from casimir import Scene, SceneError

#: SMALL with snapshots every 5 t0, 4 × 4 field maps, structure factors
#: and a wall profile of 12 bins.
SAMPLED = {
    **SMALL,
    "run.snapshots.every": 5,
    "observe.grid": [4, 4],
    "observe.structure.every": 2,
    "observe.structure.kmax": 1.0,
    "observe.wall_profile": 12,
    "observe.plane_stress": 6,
}

#: Files whose bytes do not depend on the wall clock.
EXACT_FILES = [
    "scene.toml",
    "force.csv",
    "force_histogram.csv",
    "snapshots.extxyz",
    "fields.csv",
    "structure.csv",
    "wall_profile.csv",
    "wall_halves.csv",
    "plane_stress.csv",
    "plane_force.csv",
    "done",
]


def _summary(folder: Path) -> dict:
    return json.loads((folder / "summary.json").read_text())


def assert_same_run(a: casimir.Run, b: casimir.Run) -> None:
    assert without_wall_clock(a.summary) == without_wall_clock(b.summary)
    assert a.force.keys() == b.force.keys()
    for k in a.force:
        assert a.force[k].dtype == b.force[k].dtype
        np.testing.assert_array_equal(a.force[k], b.force[k])
    for k in a.histogram:
        np.testing.assert_array_equal(a.histogram[k], b.histogram[k])
    for name in ("structure", "fields", "wall_profile", "wall_halves", "plane_stress", "plane_force"):
        x, y = getattr(a, name), getattr(b, name)
        assert (x is None) == (y is None)
        if x is not None:
            assert x.keys() == y.keys()
            for k in x:
                np.testing.assert_array_equal(x[k], y[k])
    fa, fb = list(a.snapshots()), list(b.snapshots())
    assert len(fa) == len(fb)
    for p, q in zip(fa, fb):
        assert p.time == q.time and p.box == q.box
        for k in ("positions", "velocities", "radius", "intruder"):
            np.testing.assert_array_equal(getattr(p, k), getattr(q, k))
    assert a.scene == b.scene


def test_same_scene_and_seed_give_the_cli_results(cli: Cli, tmp_path: Path) -> None:
    cli("run", "--preset", "paper-l60", *cli_sets(SAMPLED), "--quiet", "--out", tmp_path / "cli")
    run = casimir.run(Scene.preset("paper-l60", SAMPLED), out=tmp_path / "py", progress=False)
    assert run.path == tmp_path / "py"

    # The same files, and those that do not depend on the wall clock byte
    # for byte the same.
    def names(d: Path) -> list[str]:
        return sorted(p.name for p in d.iterdir() if not p.name.startswith("."))

    assert names(tmp_path / "cli") == names(tmp_path / "py")
    for f in EXACT_FILES:
        assert (tmp_path / "cli" / f).read_bytes() == (tmp_path / "py" / f).read_bytes(), f
    assert without_wall_clock(_summary(tmp_path / "cli")) == without_wall_clock(run.summary)
    cli_run = casimir.load(tmp_path / "cli")
    assert_same_run(cli_run, run)
    # load of the folder a Run came from gives that Run.
    assert_same_run(casimir.load(run.path), run)
    assert run.summary == _summary(run.path)


def test_arrays_have_the_documented_shapes_dtypes_and_units() -> None:
    run = casimir.run(Scene.preset("paper-l60", {**SAMPLED, "run.replicas": 2}), progress=False)
    s = run.summary
    assert s["complete"] is True and run.complete
    assert s["units"]["length"].startswith("d") and s["units"]["energy"] == "e0"
    windows, replicas = s["force"]["windows"], s["replicas"]
    assert windows == 10 * replicas == 20
    f = run.force
    assert list(f) == [
        "replica",
        "window",
        "t_end_t0",
        "f12_x_e0_per_d",
        "f12_y_e0_per_d",
        "temperature_e0",
        "collisions",
        "intruder0_fx_e0_per_d",
        "intruder0_fy_e0_per_d",
        "intruder1_fx_e0_per_d",
        "intruder1_fy_e0_per_d",
    ]
    for k, v in f.items():
        assert v.shape == (windows,), k
        want = np.int64 if k in ("replica", "window", "collisions") else np.float64
        assert v.dtype == want, k
    assert sorted(set(f["replica"])) == [0, 1]
    assert sorted(set(f["window"])) == list(range(10))
    # t_end in t0 of measured time: the windows end at 2, 4, ..., 20 t0.
    np.testing.assert_allclose(np.unique(f["t_end_t0"]), np.arange(2.0, 21.0, 2.0))
    # The mean of F12 over windows and replicas is the summary's (e0/d).
    assert f["f12_x_e0_per_d"].mean() == pytest.approx(s["force"]["mean"], rel=1e-9, abs=1e-12)
    assert np.all(f["temperature_e0"] > 0) and np.all(f["collisions"] > 0)
    h = run.histogram
    assert h["edges"].dtype == np.float64 and h["density"].dtype == np.float64
    assert h["count"].dtype == np.int64
    assert h["edges"].shape == (h["density"].shape[0] + 1,) == (h["count"].shape[0] + 1,)
    assert np.all(np.diff(h["edges"]) > 0)
    assert h["count"].sum() == windows
    # A density: integrates to 1 over the bins (d/e0 × e0/d).
    assert (h["density"] * np.diff(h["edges"])).sum() == pytest.approx(1.0)
    frames = list(run.snapshots())
    assert [fr.time for fr in frames] == [5.0, 10.0, 15.0, 20.0]
    n = run.scene.grains + 2
    for fr in frames:
        assert fr.positions.shape == fr.velocities.shape == (n, 2)
        assert fr.positions.dtype == fr.velocities.dtype == np.float64
        assert fr.radius.shape == fr.intruder.shape == (n,)
        assert fr.intruder.dtype == np.bool_ and fr.grains == run.scene.grains
        assert fr.box == (20.0, 20.0)
        assert np.all((fr.positions >= 0) & (fr.positions <= 20.0))
        np.testing.assert_array_equal(fr.radius[~fr.intruder], 0.5)
        np.testing.assert_array_equal(fr.radius[fr.intruder], 2.0)
        np.testing.assert_array_equal(fr.velocities[fr.intruder], 0.0)
        # Speeds in √(e0/m): ⟨v²⟩/2 per grain is about the temperature.
        t = 0.5 * (fr.velocities[~fr.intruder] ** 2).sum(axis=1).mean()
        assert 0.3 * s["temperature"] < t < 3 * s["temperature"]
    assert run.fields is not None and run.fields["ix"].shape == (16,)
    assert run.fields["ix"].dtype == np.int64 and run.fields["density_per_d2"].dtype == np.float64
    assert run.structure is not None and run.structure["k_per_d"].dtype == np.float64
    assert run.structure["stderr_reliable"].dtype == np.bool_
    assert run.fields["pxx_kinetic_e0_per_d2"].dtype == np.float64
    w = run.wall_profile
    assert w is not None and w["intruder"].dtype == np.int64 and w["bin"].shape == (24,)
    assert w["stress_e0_per_d2"].dtype == np.float64 and np.all(w["stress_e0_per_d2"] > 0)
    h = run.wall_halves
    assert h is not None and list(h["half"]) == ["near", "far", "both"] * 2
    assert h["push_e0_per_d"].dtype == np.float64 and h["windows"].dtype == np.int64
    # The near half pushes each intruder away from the other, the far half toward it.
    push = h["push_e0_per_d"]
    assert push[0] > 0 > push[1] and push[3] > 0 > push[4]
    ps = run.plane_stress
    assert ps is not None and list(ps["plane"]) == ["midline"] * 6 + ["edge"] * 6
    assert ps["bin"].dtype == np.int64 and ps["total_e0_per_d2"].dtype == np.float64
    # Both parts of the stress push in +x: positive.
    assert np.all(ps["kinetic_e0_per_d2"] > 0) and np.all(ps["collisional_e0_per_d2"] > 0)
    pf = run.plane_force
    assert pf is not None and list(pf["part"]) == ["kinetic", "collisional", "total"]
    assert pf["windows"].dtype == np.int64
    # Without the samplers: None.
    plain = casimir.run(small(), progress=False)
    assert plain.structure is None and plain.fields is None
    assert plain.wall_profile is None and plain.wall_halves is None
    assert plain.plane_stress is None and plain.plane_force is None
    assert list(plain.snapshots()) == [] and plain.snapshot_file is None


def test_without_out_nothing_stays_on_disk() -> None:
    run = casimir.run(small(), progress=False)
    path = run.path
    assert (path / "summary.json").is_file()
    del run
    gc.collect()
    assert not path.exists()


def test_results_do_not_depend_on_threads() -> None:
    scene = small(run__replicas=3)
    one = casimir.run(scene, progress=False, threads=1)
    three = casimir.run(scene, progress=False, threads=3)
    assert without_wall_clock(one.summary) == without_wall_clock(three.summary)
    for k in one.force:
        np.testing.assert_array_equal(one.force[k], three.force[k])


def test_run_releases_the_gil() -> None:
    """A Python thread counts while a run of about a second goes: it must
    advance (the engine holding the GIL would stop it for the whole run)."""
    counts: list[tuple[float, int]] = []
    stop = threading.Event()

    def count() -> None:
        n = 0
        while not stop.is_set():
            n += 1
            if n % 1000 == 0:
                counts.append((time.monotonic(), n))

    scene = Scene.preset("paper-l60", {"run.equilibration": 0, "run.duration": 60, "run.window": 6})
    t = threading.Thread(target=count)
    t.start()
    try:
        time.sleep(0.05)
        begin = time.monotonic()
        run = casimir.run(scene, progress=False)
        end = time.monotonic()
    finally:
        stop.set()
        t.join()
    assert run.complete
    assert end - begin > 0.2, "the run was too short to tell"
    during = [n for when, n in counts if begin <= when <= end]
    assert during, "the counting thread did not run while the engine ran"
    assert during[-1] - during[0] >= 50_000, (
        f"the counter barely moved: {during[-1] - during[0]} in {end - begin:.2f} s"
    )


def test_runs_in_parallel_threads_match_one_after_the_other() -> None:
    scenes = [small(intruders__separation=r) for r in (7, 9)]
    results: dict[int, casimir.Run] = {}

    def go(i: int) -> None:
        results[i] = casimir.run(scenes[i], progress=False, threads=1)

    threads = [threading.Thread(target=go, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for i, s in enumerate(scenes):
        alone = casimir.run(s, progress=False)
        assert without_wall_clock(alone.summary) == without_wall_clock(results[i].summary)


def test_ctrl_c_stops_the_run_and_writes_what_was_measured(tmp_path: Path) -> None:
    # paper-l60 with 10 t0 of equilibration and windows of 5 t0: minutes
    # planned, interrupted after 2.5 s (past the equilibration).
    scene = Scene.preset("paper-l60", {"run.equilibration": 10, "run.window": 5})
    out = tmp_path / "out"
    # A process started in the background of a non-interactive shell (as CI
    # may start this one) inherits SIGINT ignored, and then Python installs
    # no handler and interrupt_main does nothing: install the handler that
    # an interactive session has.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(2.5, _thread.interrupt_main)
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt) as info:
            casimir.run(scene, out=out, progress=False)
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, previous)
    s = _summary(out)
    assert s["complete"] is False
    assert s["duration"] < s["duration_planned"]
    for f in ("summary.json", "force.csv", "force_histogram.csv", "scene.toml"):
        assert (out / f).exists(), f
    assert not (out / "done").exists()
    rows = (out / "force.csv").read_text().count("\n") - 1
    assert rows == (s["force"]["windows"] if s["force"] else 0)
    partial = info.value.run
    assert isinstance(partial, casimir.Run) and not partial.complete
    assert partial.summary == s


def test_stop_event_and_resume(tmp_path: Path) -> None:
    scene = Scene.preset("paper-l60", {"run.equilibration": 10, "run.window": 5})
    out = tmp_path / "out"
    stop = threading.Event()
    threading.Timer(1.0, stop.set).start()
    run = casimir.run(scene, out=out, progress=False, stop=stop, checkpoint_every=0)
    assert not run.complete and run.summary["duration"] < run.summary["duration_planned"]
    # Continued with a shorter duration than planned, reached at once.
    done = casimir.resume(out, {"run.duration": run.summary["duration"] + 10}, progress=False)
    assert done.complete
    assert done.summary["resumed_at"]


def test_job_reports_progress_and_stops(tmp_path: Path) -> None:
    scene = Scene.preset("paper-l60", {"run.equilibration": 0, "run.window": 5})
    job = casimir.start(scene, out=tmp_path / "job")
    assert job.t0_planned == pytest.approx(10020.0)
    assert job.wait(timeout=1.0) is None
    assert not job.done and 0 < job.t0_done < job.t0_planned and 0 < job.fraction < 1
    assert job.collisions > 0
    job.stop()
    run = job.wait()
    assert run is not None and not run.complete
    assert run.summary["duration"] == pytest.approx(job.t0_done, abs=1.0)


def test_progress_line_without_tqdm(monkeypatch, capsys) -> None:
    monkeypatch.setitem(sys.modules, "tqdm.auto", None)
    monkeypatch.setitem(sys.modules, "tqdm", None)
    casimir.run(small(run__equilibration=2), progress=True)
    err = capsys.readouterr().err
    assert "casimir paper-l60" in err and "t0" in err and "collisions/s" in err
    # The scene's advice, as the command line prints it.
    assert "note: run.equilibration = 2 t0" in err


def test_bad_run_arguments_raise_scene_error(tmp_path: Path) -> None:
    with pytest.raises(SceneError) as info:
        casimir.run(small(), threads=0, progress=False)
    assert info.value.key == "threads"
    with pytest.raises(SceneError) as info:
        casimir.run(small(), checkpoint_every=-1, progress=False)
    assert info.value.key == "checkpoint_every"
    with pytest.raises(TypeError):
        casimir.run("paper-l60")  # type: ignore[arg-type]
    with pytest.raises(SceneError) as info:
        casimir.load(tmp_path / "nothing")
    assert info.value.key == str(tmp_path / "nothing")
    (tmp_path / "empty").mkdir()
    with pytest.raises(SceneError, match="no summary.json"):
        casimir.load(tmp_path / "empty")
    with pytest.raises(SceneError, match="not a run folder"):
        casimir.resume(tmp_path / "empty")
    # A scene the engine refuses: nothing written.
    with pytest.raises(SceneError) as info:
        casimir.run(small(run__engine="gpu", gpu__dt=0.5), out=tmp_path / "refused", progress=False)
    assert info.value.key.startswith("gpu.dt")
    assert not (tmp_path / "refused" / "summary.json").exists()
