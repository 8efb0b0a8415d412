"""Scenes: presets, files, TOML text, overrides, and bad input as SceneError
with the command line's message."""

from __future__ import annotations

import pickle

import pytest
from conftest import SMALL, Cli, cli_sets, small

import casimir
from casimir import Scene, SceneError


def test_preset_and_properties() -> None:
    s = Scene.preset("paper-l60")
    assert s.name == "paper-l60"
    assert s.grains == 1281
    assert s.box == (60.0, 60.0)
    assert s.engine == "event"
    assert s.seed == 1
    assert s.density == pytest.approx(0.366, rel=1e-3)
    assert s.restitution == 0.8
    assert s.duration == pytest.approx(10020.0)
    assert s.window == pytest.approx(33.4)
    assert s.planned_t0 == pytest.approx(10120.0)
    assert [i["diameter"] for i in s.intruders] == [8.0, 8.0]
    assert s.intruders[1]["x"] - s.intruders[0]["x"] == pytest.approx(20.0)
    assert sorted(Scene.presets()) == sorted(casimir.PRESET_NAMES)


def test_toml_is_the_resolved_scene_as_the_cli_prints_it(cli: Cli) -> None:
    s = small()
    printed = cli("scene", "--preset", "paper-l60", *cli_sets(SMALL)).stdout
    assert s.toml == printed
    # Every default is written out, and the text reads back to the same scene.
    assert "[gpu]" in s.toml and "collapse_speed" in s.toml
    assert Scene.from_toml(s.toml) == s


def test_from_file_and_from_toml(tmp_path) -> None:
    text = small().toml
    f = tmp_path / "tiny.toml"
    f.write_text(text)
    a = Scene.from_file(f)
    assert a.name == "tiny"
    assert a == Scene.from_toml(text)
    b = Scene.from_file(str(f), {"run.seed": 7})
    assert b.seed == 7 and a.seed == 1


def test_set_returns_a_new_scene_like_dash_dash_set() -> None:
    s = small()
    t = s.set("grains.density", 0.3)
    assert s.density == pytest.approx(0.366, rel=1e-2)
    assert t.density == pytest.approx(0.3, rel=1e-2)
    # A string is read as the command line reads the text after `=`.
    assert s.set("run.engine", "gpu").engine == "gpu"
    assert s.set("grains.density", "0.3") == t
    # A default derived from a changed key follows it (the GPU time step
    # and the initial temperature depend on the density).
    assert Scene.preset("paper-l60", {**SMALL, "grains.density": 0.3}) == t
    # Several overrides at once, as repeated --set flags.
    u = Scene.preset("paper-l60").set_many(SMALL)
    assert u == s
    assert Scene.preset("paper-l60").set_many([f"{k}={v}" for k, v in SMALL.items()]) == s


def test_scenes_pickle() -> None:
    s = small().set("grains.density", 0.3)
    t = pickle.loads(pickle.dumps(s))
    assert t == s and t.name == s.name
    # The copy keeps the scene as given: derived defaults still follow.
    assert t.set("grains.density", 0.35) == s.set("grains.density", 0.35)


def _cli_error(cli: Cli, *args: str) -> str:
    r = cli(*args, check=False)
    assert r.returncode == 2, r.stderr
    line = r.stderr.strip().splitlines()[-1]
    assert line.startswith("error: ")
    return line.removeprefix("error: ")


@pytest.mark.parametrize(
    ("key", "value", "text"),
    [
        ("grains.densty", 0.3, "0.3"),
        ("grains.density", 2.0, "2.0"),
        ("grains.density", "abc", "abc"),
        ("run.engine", "cpu", "cpu"),
        ("collisions.restitution", 1.5, "1.5"),
        ("run.duration", -1, "-1"),
    ],
)
def test_bad_keys_and_values_raise_scene_error_with_the_cli_message(cli: Cli, key, value, text) -> None:
    with pytest.raises(SceneError) as info:
        Scene.preset("paper-l60").set(key, value)
    e = info.value
    assert isinstance(e, ValueError)
    assert e.key.startswith(key.split(".")[0])
    assert str(e) == f"{e.key}: {e.message}"
    assert str(e) == _cli_error(cli, "scene", "--preset", "paper-l60", "--set", f"{key}={text}")


def test_the_key_named_is_the_bad_one() -> None:
    with pytest.raises(SceneError) as info:
        Scene.preset("paper-l60").set("grains.densty", 0.3)
    assert info.value.key == "grains.densty"
    with pytest.raises(SceneError) as info:
        Scene.preset("paper-l60").set("grains.density", 2.0)
    assert info.value.key == "grains.density"
    assert "grains.density" in str(info.value)


def test_bad_files_and_presets(cli: Cli, tmp_path) -> None:
    missing = tmp_path / "missing.toml"
    with pytest.raises(SceneError) as info:
        Scene.from_file(missing)
    assert info.value.key == str(missing)
    assert str(info.value) == _cli_error(cli, "scene", str(missing))
    bad = tmp_path / "bad.toml"
    bad.write_text("version = 1\n[box\nsize = 3\n")
    with pytest.raises(SceneError) as info:
        Scene.from_file(bad)
    assert "not valid TOML" in str(info.value)
    assert str(info.value) == _cli_error(cli, "scene", str(bad))
    with pytest.raises(SceneError) as info:
        Scene.preset("paper-l61")
    assert info.value.key == "--preset"
    assert str(info.value) == _cli_error(cli, "scene", "--preset", "paper-l61")
    with pytest.raises(SceneError):
        Scene.from_toml("version = 1\n[box]\nsize = 20.0\n[grains]\ndensity = 0.3\n[bogus]\nx = 1\n")


def test_bad_override_forms() -> None:
    with pytest.raises(SceneError) as info:
        Scene.preset("paper-l60", ["grains.density"])
    assert info.value.key == "--set"
    with pytest.raises(SceneError) as info:
        Scene.preset("paper-l60").set("grains..density", 0.3)
    assert info.value.key == "--set"
    with pytest.raises(SceneError) as info:
        Scene.preset("paper-l60").set("grains.density", object())
    assert info.value.key == "grains.density"
