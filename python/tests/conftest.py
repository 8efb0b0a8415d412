"""Shared helpers: the `casimir` binary to compare with, and small scenes."""

from __future__ import annotations

import json
import os
import subprocess
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

import casimir

REPO = Path(__file__).resolve().parents[2]

#: Two intruders (D = 4 d, R = 8 d) in a 20 d box, 137 grains: 10 force
#: windows of 2 t0 after 2 t0 of equilibration (a few hundredths of a second).
SMALL: dict[str, Any] = {
    "box.size": 20,
    "intruders.diameter": 4,
    "intruders.separation": 8,
    "run.equilibration": 2,
    "run.window": 2,
    "run.duration": 20,
}

#: summary.json fields that depend on the wall clock.
WALL_CLOCK = ("wall_seconds", "collisions_per_second", "events_per_second")


def small(**extra: Any) -> casimir.Scene:
    """paper-l60 shrunk to SMALL, with `extra` overrides (dots as `__`)."""
    sets = dict(SMALL)
    sets.update({k.replace("__", "."): v for k, v in extra.items()})
    return casimir.Scene.preset("paper-l60", sets)


def cli_sets(sets: dict[str, Any]) -> list[str]:
    """`--set key=value` flags for a dict of overrides."""
    out: list[str] = []
    for k, v in sets.items():
        text = json.dumps(v) if isinstance(v, list) else str(v).lower() if isinstance(v, bool) else str(v)
        out += ["--set", f"{k}={text}"]
    return out


def without_wall_clock(summary: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in summary.items() if k not in WALL_CLOCK}


def _binary() -> Path | None:
    env = os.environ.get("CASIMIR_BIN")
    if env:
        return Path(env)
    p = REPO / "target" / "release" / "casimir"
    return p if p.exists() else None


Cli = Callable[..., subprocess.CompletedProcess[str]]


@pytest.fixture(scope="session")
def cli() -> Cli:
    """Runs the `casimir` binary (CASIMIR_BIN, else target/release/casimir)."""
    path = _binary()
    if path is None:
        pytest.skip("no casimir binary: build it with `cargo build --release` or set CASIMIR_BIN")
    if not path.is_file():
        pytest.fail(f"CASIMIR_BIN={path} does not exist")

    def call(*args: Any, check: bool = True) -> subprocess.CompletedProcess[str]:
        r = subprocess.run([str(path), *map(str, args)], capture_output=True, text=True, check=False)
        if check and r.returncode != 0:
            raise AssertionError(f"casimir {' '.join(map(str, args))}: exit {r.returncode}\n{r.stderr}")
        return r

    return call
