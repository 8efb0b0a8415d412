"""Reading run folders and scans: ``load``, ``load_scan``, ``Run``, ``Frame``.

A run folder is what ``casimir run --out DIR`` (or ``casimir.run(scene,
out=DIR)``) writes: ``summary.json``, ``force.csv``, ``force_histogram.csv``,
``scene.toml``, and where the scene asks for them ``snapshots.extxyz``,
``fields.csv`` and ``structure.csv``. Every column name carries its unit.
"""

from __future__ import annotations

import csv
import json
import os
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import _casimir
from ._casimir import Scene
from ._errors import scene_error

#: Columns read as int64 wherever they appear (all others float64, but
#: those of BOOL_COLUMNS and the text columns of a merged scan).
INT_COLUMNS = frozenset(
    {"replica", "window", "collisions", "ix", "iy", "modes", "samples", "count", "index", "intruder", "bin", "windows"}
)
#: Columns of "true"/"false", read as bool.
BOOL_COLUMNS = frozenset({"stderr_reliable", "f_stderr_reliable"})

Columns = dict[str, NDArray[Any]]


def _number(text: str) -> float:
    return float(text) if text != "" else float("nan")


def _column(name: str, values: list[str], infer_text: bool) -> NDArray[Any]:
    """One CSV column as an array of its documented dtype."""
    if name in INT_COLUMNS and all(v != "" for v in values):
        return np.array([int(v) for v in values], dtype=np.int64)
    if name in BOOL_COLUMNS:
        if all(v in ("true", "false") for v in values):
            return np.array([v == "true" for v in values], dtype=bool)
        # Unfinished points of a scan leave it empty: True, False or None.
        return np.array([None if v == "" else v == "true" for v in values], dtype=object)
    try:
        return np.array([_number(v) for v in values], dtype=np.float64)
    except ValueError:
        if not infer_text:
            raise
        return np.array(values, dtype=object)


def read_csv(path: Path, infer_text: bool = False) -> Columns:
    """A CSV file with a header as {column: array} (one entry per row)."""
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    if not rows:
        raise scene_error(str(path), "is empty: expected a CSV header")
    header, body = rows[0], rows[1:]
    columns = list(zip(*body)) if body else [() for _ in header]
    return {name: _column(name, list(col), infer_text) for name, col in zip(header, columns)}


@dataclass(frozen=True)
class Frame:
    """One snapshot: a replica's configuration at the end of an interval.

    Particles are the grains, then the intruders in scene order (the event
    engine keeps its grains sorted by cell, so a grain's row may change
    between frames).

    Attributes:
        time: measured time since the end of equilibration (t0).
        box: (Lx, Ly) of the periodic box (d).
        positions: (N, 2) float64, centres (d), wrapped into the box.
        velocities: (N, 2) float64 (√(e0/m)); zero for intruders.
        radius: (N,) float64 (d): 0.5 for grains, D/2 for intruders.
        intruder: (N,) bool, True for the intruders' rows.
    """

    time: float
    box: tuple[float, float]
    positions: NDArray[np.float64]
    velocities: NDArray[np.float64]
    radius: NDArray[np.float64]
    intruder: NDArray[np.bool_]

    @property
    def grains(self) -> int:
        """Number of grains in the frame (N less the intruders)."""
        return int(np.count_nonzero(~self.intruder))


class Run:
    """A run's results, read from its folder (``casimir.run`` or ``load``).

    Attributes:
        path: the run folder (a temporary folder, removed with this object,
            for a run made without ``out``).
        scene: the resolved scene of the run (its scene.toml).
        summary: summary.json as a dict (units in ``summary["units"]`` and in
            the field names' documentation, docs/model.md): ``complete``,
            ``temperature`` (e0), ``force`` (``mean`` e0/d, ``mean_reduced``
            F·D/T0, ``stderr_reduced``, ...), ``events``, ...
        force: force.csv as {column: array}, one entry per window and
            replica in file order: ``replica``, ``window`` and
            ``collisions`` int64; ``t_end_t0`` (t0), ``f12_x_e0_per_d``,
            ``f12_y_e0_per_d`` (e0/d), ``temperature_e0`` (e0) and
            ``intruder{k}_fx_e0_per_d``, ``intruder{k}_fy_e0_per_d`` (e0/d)
            float64. Empty arrays without force windows.
        histogram: the F12 histogram of force_histogram.csv: ``edges``
            (bins + 1,) float64 (e0/d), ``density`` (bins,) float64 (d/e0),
            ``count`` (bins,) int64.
        structure: structure.csv as {column: array} (k in d⁻¹, S_AB with
            their stderr and, for a driven scene, the theory, units in the
            names), or None when the scene sampled no structure factors.
        fields: fields.csv as {column: array}, one entry per cell (``ix``,
            ``iy`` int64; ``x_d``, ``y_d``, ``density_per_d2``,
            ``temperature_e0``, ``ux_sqrt_e0_per_m``, the kinetic stress
            ``pxx_kinetic_e0_per_d2``, ...), or None when the scene made no
            field maps.
        wall_profile: wall_profile.csv as {column: array}, one entry per
            intruder and angular bin (``intruder``, ``bin`` int64;
            ``theta_from_deg``, ``stress_e0_per_d2``, its stderr, ...), or
            None when the scene asked for no ``observe.wall_profile``.
        wall_halves: wall_halves.csv as {column: array}: each intruder's push
            away from its nearest neighbour (e0/d) from the ``near``, ``far``
            and ``both`` halves of its wall (``half`` str), or None without a
            wall profile or a second intruder.
        plane_stress: plane_stress.csv as {column: array}: P_xx through the
            midline x = L/2 and the edge x = 0 by height (``plane`` str,
            ``bin`` int64; ``y_from_d``, ``kinetic_e0_per_d2``,
            ``collisional_e0_per_d2``, ``total_e0_per_d2`` and their stderr),
            or None when the scene asked for no ``observe.plane_stress``.
        plane_force: plane_force.csv as {column: array}: F12 as the planes
            carry it, ∫ [P_xx(L/2) − P_xx(0)] dy (e0/d), by ``part`` (str:
            kinetic, collisional, total), or None without a plane stress or
            without a pair split by the midline (one intruder in each half).
    """

    path: Path
    scene: Scene
    summary: dict[str, Any]
    force: Columns
    histogram: Columns
    structure: Columns | None
    fields: Columns | None
    wall_profile: Columns | None
    wall_halves: Columns | None
    plane_stress: Columns | None
    plane_force: Columns | None

    def __init__(self, path: str | os.PathLike[str], _keep: tempfile.TemporaryDirectory[str] | None = None):
        path = Path(path)
        if not path.is_dir():
            raise scene_error(str(path), "is not a folder: expected a run folder (casimir run --out)")
        summary = path / "summary.json"
        if not summary.is_file():
            raise scene_error(
                str(path),
                "has no summary.json: not a run folder, or a run that has not ended "
                "(resume a killed run with casimir.resume)",
            )
        self.path = path
        self._keep = _keep
        with open(summary, encoding="utf-8") as f:
            self.summary = json.load(f)
        self.scene = Scene.from_toml((path / "scene.toml").read_text(encoding="utf-8"), name=path.name)
        self.force = read_csv(path / "force.csv")
        self.histogram = _histogram(read_csv(path / "force_histogram.csv"))
        self.structure = read_csv(path / "structure.csv") if (path / "structure.csv").is_file() else None
        self.fields = read_csv(path / "fields.csv") if (path / "fields.csv").is_file() else None
        self.wall_profile = read_csv(path / "wall_profile.csv") if (path / "wall_profile.csv").is_file() else None
        halves = path / "wall_halves.csv"
        self.wall_halves = read_csv(halves, infer_text=True) if halves.is_file() else None
        planes, plane_force = path / "plane_stress.csv", path / "plane_force.csv"
        self.plane_stress = read_csv(planes, infer_text=True) if planes.is_file() else None
        self.plane_force = read_csv(plane_force, infer_text=True) if plane_force.is_file() else None

    @property
    def complete(self) -> bool:
        """Whether the run reached its planned duration (summary ``complete``)."""
        return bool(self.summary["complete"])

    @property
    def snapshot_file(self) -> Path | None:
        """The run's snapshots.extxyz, or None when it wrote none."""
        p = self.path / "snapshots.extxyz"
        return p if p.is_file() else None

    def snapshots(self) -> Iterator[Frame]:
        """The snapshot frames (``run.snapshots.every``), read one at a time.

        Each is a ``Frame`` with ``time`` (t0), ``positions`` and
        ``velocities`` as (N, 2) float64 arrays (d, √(e0/m)), ``radius``
        (N,) (d) and ``intruder`` (N,) bool. None at all when the scene asked
        for no snapshots.
        """
        path = self.snapshot_file
        if path is None:
            return
        for time, box, pos, vel, radius, intruder in _casimir.SnapshotReader(path):
            yield Frame(time, box, pos, vel, radius, intruder)

    def __repr__(self) -> str:
        s = self.summary
        f = s.get("force")
        force = f", F·D/{f['reduced_by']} = {f['mean_reduced']:+.4f} ± {f['stderr_reduced']:.4f}" if f else ""
        state = "complete" if self.complete else "INCOMPLETE"
        return (
            f"Run({str(self.path)!r}: {s['engine']} engine, {s['grains']} grains, "
            f"{s['duration']:.1f} of {s['duration_planned']:.1f} t0 ({state}){force})"
        )


def _histogram(table: Columns) -> Columns:
    low = table["f12_low_e0_per_d"]
    high = table["f12_high_e0_per_d"]
    edges = np.concatenate([low, high[-1:]]) if len(low) else np.zeros(0)
    return {
        "edges": edges.astype(np.float64),
        "density": table["density_d_per_e0"].astype(np.float64),
        "count": table["count"].astype(np.int64),
    }


def load(path: str | os.PathLike[str]) -> Run:
    """Reads the run folder ``path`` (``casimir run --out``) into a ``Run``.

    Raises ``SceneError`` naming the path when it is not a run folder.
    """
    return Run(path)


def load_scan(path: str | os.PathLike[str], as_pandas: bool | None = None) -> Any:
    """Reads a scan as its merged table, one row per point in scan order.

    ``path`` is a scan folder (``casimir scan --out DIR``: merged afresh, as
    ``casimir merge DIR`` merges it, writing nothing into the folder) or a
    merged table (``merged.csv``). The columns are those of merged.csv:
    ``index``, ``point``, the varied keys, ``status``, then ``engine``,
    ``lx_d``, ``ly_d``, ``density_per_d2``, ``restitution``,
    ``separation_d``, ``diameter_d``, ``f_d_over_t0`` (F·D/T0) and its
    ``_stderr``, the theory's ``theory_f_d_over_t0_full``/``_k2`` (and
    ``_enskog``), ``f_e0_per_d`` (e0/d), ``temperature_e0`` (e0),
    ``collision_frequency_per_t0``, ``pressure_e0_per_d2``, ``windows``,
    ``duration_t0``, ``wall_seconds``; points not finished have NaN there.

    Returns a pandas DataFrame when pandas is installed (or ``as_pandas``
    is True), else a dict {column: NumPy array} (text columns as object
    arrays, numbers as float64, ``index`` as int64).
    """
    path = Path(path)
    if path.is_dir():
        if not (path / "scan.json").is_file():
            raise scene_error(str(path), "has no scan.json: not a scan folder (casimir scan --out)")
        with tempfile.TemporaryDirectory(prefix="casimir-merge-") as tmp:
            csv_path = Path(_casimir.merge_scan(path, Path(tmp) / "merged.csv"))
            table = read_csv(csv_path, infer_text=True)
    elif path.is_file():
        table = read_csv(path, infer_text=True)
    else:
        raise scene_error(str(path), "does not exist: expected a scan folder or its merged.csv")
    if as_pandas is False:
        return table
    try:
        import pandas as pd  # type: ignore[import-untyped]
    except ImportError:
        if as_pandas:
            raise
        return table
    return pd.DataFrame(table)
