"""casimir.theory: the numbers of `casimir theory`, as arrays."""

from __future__ import annotations

import csv
import io
import json

import numpy as np
import pytest
from conftest import Cli

from casimir import SceneError, theory


def _csv(text: str) -> dict[str, np.ndarray]:
    rows = list(csv.reader(io.StringIO(text)))
    return {name: np.array([float(r[i]) for r in rows[1:]]) for i, name in enumerate(rows[0])}


def test_mean_field_is_casimir_theory_json(cli: Cli) -> None:
    for n, alpha, gamma in [(0.366, 0.8, 1.0), (0.5, 0.9, 2.0), (0.3, 1.0, 1.0)]:
        got = theory.mean_field(n, alpha, gamma, boxes=[60])
        want = json.loads(
            cli("theory", "--json", "--density", n, "--restitution", alpha, "--gamma", gamma, "--box", 60).stdout
        )
        assert got == want
    m = theory.mean_field(0.366, 0.8)
    # T0 (e0) and ν0 (1/t0) of the paper's state; the Enskog transport.
    assert m["temperature_mean_field"] == pytest.approx(1.8355, abs=1e-4)
    assert m["collision_frequency_mean_field"] == pytest.approx(3.0267, abs=1e-4)
    assert set(m["transport"]) >= {"shear_viscosity", "bulk_viscosity", "thermal_conductivity", "mu"}
    assert m["state"] == "driven" and theory.mean_field(0.3, 1.0)["state"] == "equilibrium"


def test_force_is_casimir_theory_force(cli: Cli) -> None:
    for kernel in ("elastic", "enskog"):
        want = _csv(
            cli("theory", "force", "--box", 60, "--from", 12, "--to", 40, "--step", 4, "--kernel", kernel).stdout
        )
        got = theory.force(60, 8, want["separation"], kernel=kernel)
        assert got.full.dtype == got.k2.dtype == np.float64
        np.testing.assert_array_equal(got.full, want["force_full"])
        np.testing.assert_array_equal(got.k2, want["force_k2"])
    want = _csv(
        cli(
            "theory",
            "--density",
            0.5,
            "--restitution",
            0.9,
            "force",
            "--box",
            40,
            "--diameter",
            4,
            "--from",
            6,
            "--to",
            20,
            "--step",
            7,
            "--cutoff-scale",
            0.5,
        ).stdout
    )
    got = theory.force(40, 4, want["separation"], density=0.5, restitution=0.9, cutoff_scale=0.5)
    np.testing.assert_array_equal(got.full, want["force_full"])


def test_force_boundary_is_casimir_theory_force_method_boundary(cli: Cli) -> None:
    # A small box (24 d, intruders of 4 d) keeps it to a few seconds.
    want = _csv(
        cli(
            "theory", "force", "--method", "boundary", "--box", 24, "--diameter", 4,
            "--from", 8, "--to", 10, "--step", 2, "--kernel", "enskog",
        ).stdout
    )
    got = theory.force_boundary(24, 4, want["separation"], kernel="enskog", threads=2)
    assert got.dtype == np.float64
    np.testing.assert_array_equal(got, want["force_boundary"])
    with pytest.raises(SceneError, match="spacing"):
        theory.force_boundary(24, 4, [8.0], spacing=0.7)


def test_force_layers_is_casimir_theory_force_method_momentum_with_layers(cli: Cli) -> None:
    # The small box of the momentum balance's test, 40 t0, the staircase.
    flags = [
        "theory", "force", "--method", "momentum", "--box", 16, "--diameter", 4,
        "--from", 6, "--to", 6, "--step", 2, "--duration", 40, "--wall", "no-slip",
        "--intruder-restitution", 0.7,
    ]
    want = _csv(cli(*flags).stdout)
    got = theory.force_layers(
        16, 4, want["separation"], intruder_restitution=0.7, wall="no-slip",
        duration=40, advection=False, threads=2,
    )
    for name, column in got.items():
        assert column.dtype == np.float64
        np.testing.assert_array_equal(column, want[name], err_msg=name)
    # The adiabatic column is the plain momentum balance's, on the same noise.
    mean, _ = theory.force_momentum(16, 4, want["separation"], duration=40, threads=2)
    np.testing.assert_array_equal(got["force_momentum"], mean)
    assert got["layers_shift"][0] != 0.0
    with pytest.raises(SceneError, match="intruder_restitution"):
        theory.force_layers(16, 4, [6.0], intruder_restitution=1.5, duration=40)


def test_drift_is_casimir_theory_drift(cli: Cli) -> None:
    want = _csv(cli("theory", "drift", "--box", 30, "--from", 12, "--to", 15, "--step", 3).stdout)
    got = theory.drift(30, 8, want["separation_d"], wall="no-slip")
    columns = {
        "drag_x": "drag_x_m_per_t0",
        "drag_y": "drag_y_m_per_t0",
        "drift_energy": "drift_energy_e0",
        "share_along": "share_along",
        "share_across": "share_across",
        "drift_share": "drift_share",
    }
    for name, column in got.items():
        assert column.dtype == np.float64
        np.testing.assert_array_equal(column, want[columns[name]], err_msg=name)
    with pytest.raises(SceneError, match="spacing"):
        theory.drift(30, 8, [12.0], spacing=0.7)


def test_drift_inertia_is_casimir_theory_drift_inertia(cli: Cli) -> None:
    flags = ["theory", "drift", "--box", 30, "--from", 12, "--to", 12, "--inertia", "--hermite", 3]
    want = _csv(cli(*flags).stdout)
    got = theory.drift(30, 8, want["separation_d"], inertia=True, hermite=3)
    columns = {
        "drift_share": "drift_share",
        "share_inertial": "share_inertial",
        "drift_energy_inertial": "drift_energy_inertial_e0",
        "drag_ratio_along": "drag_ratio_along",
        "drag_ratio_across": "drag_ratio_across",
        "share_inertial_stokes_drift": "share_inertial_stokes_drift",
    }
    for name, column in columns.items():
        np.testing.assert_array_equal(got[name], want[column], err_msg=name)
    with pytest.raises(SceneError, match="hermite"):
        theory.drift(30, 8, [12.0], inertia=True, hermite=5)


def test_force_drift_free_is_casimir_theory_force_method_momentum_without_drift(cli: Cli) -> None:
    # The small box of the momentum balance's test, 40 t0, the staircase.
    flags = [
        "theory", "force", "--method", "momentum", "--box", 16, "--diameter", 4,
        "--from", 6, "--to", 6, "--step", 2, "--duration", 40, "--wall", "no-slip",
        "--remove-drift",
    ]
    want = _csv(cli(*flags).stdout)
    got = theory.force_drift_free(
        16, 4, want["separation"], wall="no-slip", duration=40, advection=False, threads=2,
    )
    for name, column in got.items():
        assert column.dtype == np.float64
        np.testing.assert_array_equal(column, want[name], err_msg=name)
    # The plain column is the plain momentum balance's, on the same noise.
    mean, _ = theory.force_momentum(16, 4, want["separation"], duration=40, threads=2)
    np.testing.assert_array_equal(got["force_momentum"], mean)
    assert got["drift_share"][0] != 0.0
    with pytest.raises(SceneError, match="duration"):
        theory.force_drift_free(16, 4, [6.0], duration=-1.0)


def test_force_momentum_is_casimir_theory_force_method_momentum(cli: Cli) -> None:
    # A small box (16 d, intruders of 4 d) and 40 t0 keep it to seconds.
    want = _csv(
        cli(
            "theory", "force", "--method", "momentum", "--box", 16, "--diameter", 4,
            "--from", 6, "--to", 6, "--step", 2, "--duration", 40,
        ).stdout
    )
    mean, stderr = theory.force_momentum(16, 4, want["separation"], duration=40, threads=2)
    assert mean.dtype == np.float64
    np.testing.assert_array_equal(mean, want["force_momentum"])
    np.testing.assert_array_equal(stderr, want["force_momentum_stderr"])
    with pytest.raises(SceneError, match="duration"):
        theory.force_momentum(16, 4, [6.0], duration=0)
    slip = _csv(
        cli(
            "theory", "force", "--method", "momentum", "--box", 16, "--diameter", 4,
            "--from", 6, "--to", 6, "--step", 2, "--duration", 40, "--wall", "slip",
        ).stdout
    )
    mean, _ = theory.force_momentum(16, 4, slip["separation"], wall="slip", duration=40, threads=2)
    np.testing.assert_array_equal(mean, slip["force_momentum"])
    assert mean[0] != want["force_momentum"][0]
    with pytest.raises(SceneError, match="wall"):
        theory.force_momentum(16, 4, [6.0], wall="rough", duration=40)
    plain = _csv(
        cli(
            "theory", "force", "--method", "momentum", "--box", 16, "--diameter", 4,
            "--from", 6, "--to", 6, "--step", 2, "--duration", 40, "--control", "none",
            "--seed", 5,
        ).stdout
    )
    mean, _ = theory.force_momentum(
        16, 4, plain["separation"], duration=40, control="none", seed=5, threads=2
    )
    np.testing.assert_array_equal(mean, plain["force_momentum"])
    assert mean[0] != want["force_momentum"][0]
    with pytest.raises(SceneError, match="control"):
        theory.force_momentum(16, 4, [6.0], control="mirror", duration=40)
    advected = _csv(
        cli(
            "theory", "force", "--method", "momentum", "--box", 16, "--diameter", 4,
            "--from", 6, "--to", 6, "--step", 2, "--duration", 40, "--advection",
        ).stdout
    )
    mean, _ = theory.force_momentum(16, 4, advected["separation"], duration=40, advection=True, threads=2)
    np.testing.assert_array_equal(mean, advected["force_momentum"])
    assert mean[0] != want["force_momentum"][0]


def test_force_keeps_the_shape_of_the_separations() -> None:
    full, k2 = theory.force(60, 8, 20.0)
    assert full.shape == k2.shape == ()
    r = np.array([[12.0, 16.0], [20.0, 24.0]])
    f = theory.force(60, 8, r)
    assert f.full.shape == f.k2.shape == (2, 2)
    np.testing.assert_array_equal(f.full.ravel(), theory.force(60, 8, r.ravel()).full)
    # Symmetric about R = L/2, where the force vanishes.
    assert abs(theory.force(60, 8, 30.0).full) < 1e-12
    assert theory.force(60, 8, [12.0]).full[0] > 0


def test_structure_is_casimir_theory_structure(cli: Cli) -> None:
    want = _csv(cli("theory", "structure", "--kmin", 0.1, "--kmax", 1, "--points", 7).stdout)
    got = theory.structure(want["k"])
    assert list(got) == ["k", "S_nn", "S_nT", "S_TT", "S_ll", "S_tt"]
    for k, v in want.items():
        np.testing.assert_array_equal(got[k], v)
        assert got[k].dtype == np.float64 and got[k].shape == (7,)


def test_bad_theory_arguments_name_the_argument() -> None:
    cases = [
        (lambda: theory.mean_field(2.0, 0.8), "density"),
        (lambda: theory.mean_field(0.3, 1.5), "restitution"),
        (lambda: theory.mean_field(0.3, 0.8, gamma=0), "gamma"),
        (lambda: theory.mean_field(0.3, 0.8, boxes=[1]), "boxes"),
        (lambda: theory.force(60, 8, [4.0]), "separations"),
        (lambda: theory.force(60, 8, [56.0]), "separations"),
        (lambda: theory.force(10, 8, [12.0]), "box"),
        (lambda: theory.force(60, -1, [12.0]), "diameter"),
        (lambda: theory.force(60, 8, [12.0], kernel="virial"), "kernel"),
        (lambda: theory.force(60, 8, [12.0], cutoff_scale=0), "cutoff_scale"),
        (lambda: theory.structure([0.0]), "k"),
        (lambda: theory.structure([1.0], density=-1), "density"),
    ]
    for call, key in cases:
        with pytest.raises(SceneError) as info:
            call()
        assert info.value.key == key, str(info.value)
        assert str(info.value).startswith(f"{key}: ")


def test_cold_layers_are_casimir_theory_layers(cli: Cli) -> None:
    # h = 1 d keeps it to a second; the command's outside profile is the
    # free-area-weighted mean of T0 + δT̄ over 0.5 d bins about the right
    # intruder (42, 30), in the half plane x > 42, from r0 = 4.5 d.
    want = _csv(cli("theory", "layers", "--box", 60, "--separation", 24, "--spacing", 1).stdout)
    got = theory.cold_layers(60, 24, spacing=1)
    t0 = theory.mean_field(0.366, 0.8)["temperature_mean_field"]
    assert got.x.dtype == np.float64 and got.x.shape == got.delta_temperature.shape
    dx, dy = got.x - 42.0, got.y - 30.0
    r = np.hypot(dx, dy)
    index = np.floor((r - 4.5) / 0.5)
    for i, (r_mid, t_want) in enumerate(zip(want["r_d"], want["temperature_theory_e0"])):
        cells = (index == i) & (dx > 0)
        w = got.free_fraction[cells]
        t = np.sum(w * (t0 + got.delta_temperature[cells])) / np.sum(w)
        assert r_mid == pytest.approx(4.75 + 0.5 * i)
        assert t == pytest.approx(t_want, rel=1e-12)
    # The layer is cold and dense at the wall; the kinetic sink is the
    # first-order flux at the wall's temperature (pressure shift aside).
    wall = index == 0
    assert np.all(got.delta_temperature[wall] < 0) and np.all(got.delta_density[wall] > 0)
    assert got.wall_temperature < t0 and got.flux > 0
    elastic = theory.cold_layers(60, 24, spacing=1, intruder_restitution=1.0)
    assert elastic.flux == 0.0 and not np.any(elastic.delta_temperature)
    for call, key in [
        (lambda: theory.cold_layers(60, 24, sink=-1.0), "sink"),
        (lambda: theory.cold_layers(60, 24, sink=0.2, intruder_restitution=0.8), "sink"),
        (lambda: theory.cold_layers(60, 24, intruder_restitution=1.5), "intruder_restitution"),
        (lambda: theory.cold_layers(60, 24.3), "spacing"),
        (lambda: theory.cold_layers(60, 8), "separation"),
    ]:
        with pytest.raises(SceneError) as info:
            call()
        assert info.value.key == key, str(info.value)
