"""Type stubs of the compiled module ``casimir._casimir``.

Units: lengths in d (grain diameter), times in t0, energies in e0
(docs/model.md).
"""

import os
from collections.abc import Iterable, Mapping
from typing import Any, TypeAlias, final

import numpy as np
from numpy.typing import NDArray

__version__: str
PRESET_NAMES: list[str]

class SceneError(ValueError):
    """Bad input: a scene key, a value, a file or an argument. ``str(e)`` is
    the command line's one-line message ``key: message``."""

    key: str
    """The scene key, file or argument that was wrong (``grains.density``)."""
    message: str
    """What is wrong and what is allowed."""

class RunError(RuntimeError):
    """A run that could not go on (no GPU adapter, an engine failure)."""

Overrides: TypeAlias = Mapping[str, Any] | Iterable[str] | None

@final
class Scene:
    """A validated scene with every default filled in (immutable)."""

    @staticmethod
    def preset(name: str, overrides: Overrides = None) -> Scene:
        """A built-in scene (paper-l60, paper-l80, driven-bulk,
        elastic-disks), with overrides {key: value} or ["key=value", ...]
        applied together as repeated ``--set`` flags."""
    @staticmethod
    def from_file(path: str | os.PathLike[str], overrides: Overrides = None) -> Scene:
        """A scene file (TOML, ``version = 1``), with optional overrides."""
    @staticmethod
    def from_toml(text: str, overrides: Overrides = None, name: str = "scene") -> Scene:
        """A scene from TOML text; ``name`` names it in errors and repr."""
    @staticmethod
    def presets() -> list[str]:
        """The names of the built-in scenes."""
    def set(self, key: str, value: Any) -> Scene:
        """A new scene with ``key`` set to ``value`` as ``--set key=value``
        sets it (a string is read as the text after ``=``)."""
    def set_many(self, overrides: Mapping[str, Any] | Iterable[str]) -> Scene:
        """A new scene with several overrides applied together."""
    @property
    def toml(self) -> str:
        """The resolved scene as TOML, every default written out."""
    @property
    def name(self) -> str:
        """The preset, the file's stem, or ``from_toml``'s name."""
    @property
    def grains(self) -> int:
        """Grains per replica."""
    @property
    def box(self) -> tuple[float, float]:
        """(Lx, Ly) in d."""
    @property
    def density(self) -> float:
        """Number density over the area outside the intruders (d⁻²)."""
    @property
    def restitution(self) -> float:
        """Normal restitution α."""
    @property
    def engine(self) -> str:
        """``"event"`` or ``"gpu"``."""
    @property
    def seed(self) -> int:
        """Random seed."""
    @property
    def replicas(self) -> int:
        """Independent replicas run together."""
    @property
    def duration(self) -> float:
        """Measured duration per replica (t0)."""
    @property
    def equilibration(self) -> float:
        """Unmeasured equilibration (t0)."""
    @property
    def window(self) -> float | None:
        """Force window (t0), None without windows."""
    @property
    def snapshot_every(self) -> float | None:
        """Time between two snapshots (t0), None without snapshots."""
    @property
    def planned_t0(self) -> float:
        """Simulated time per replica, equilibration included (t0)."""
    @property
    def intruders(self) -> list[dict[str, float]]:
        """The intruders: ``x``, ``y`` (centre, d) and ``diameter`` (d)."""
    @property
    def advice(self) -> list[str]:
        """Advice on the run lengths (the command line's ``note:`` lines)."""
    def __eq__(self, other: object) -> bool: ...
    def __hash__(self) -> int: ...

@final
class RunHandle:
    """A run going on a thread of its own."""

    @property
    def t0_done(self) -> float:
        """Simulated time done per replica, equilibration included (t0)."""
    @property
    def t0_planned(self) -> float:
        """Simulated time planned per replica, equilibration included (t0)."""
    @property
    def collisions(self) -> int:
        """Grain–grain collisions so far (all replicas)."""
    @property
    def elapsed(self) -> float:
        """Wall-clock seconds since the start."""
    @property
    def path(self) -> str:
        """The run's output folder."""
    @property
    def done(self) -> bool:
        """Whether the run has ended."""
    @property
    def stopping(self) -> bool:
        """Whether a stop was asked for."""
    def stop(self) -> None:
        """Stops at the next interval boundary (what was measured is written)."""
    def wait(self, timeout: float | None = None) -> bool:
        """Waits without the GIL until the end or ``timeout`` seconds;
        returns whether the run has ended."""
    def result(self) -> bool:
        """True if the run reached its duration, False if stopped early;
        raises what stopped it if it failed."""

@final
class SnapshotReader:
    """The frames of a snapshots.extxyz file, one at a time."""

    def __init__(self, path: str | os.PathLike[str]) -> None: ...
    def __iter__(self) -> SnapshotReader: ...
    def __next__(
        self,
    ) -> tuple[
        float,
        tuple[float, float],
        NDArray[np.float64],
        NDArray[np.float64],
        NDArray[np.float64],
        NDArray[np.bool_],
    ]:
        """(time t0, box d, positions (N, 2) d, velocities (N, 2) √(e0/m),
        radius (N,) d, intruder (N,) bool)."""

def start(
    scene: Scene,
    out: str | os.PathLike[str],
    threads: int | None = None,
    checkpoint_every: float = 120.0,
    resume: bool = False,
) -> RunHandle:
    """Starts ``scene`` writing ``out`` as ``casimir run --out`` does."""

def gpu_adapter() -> str | None:
    """The GPU adapter the GPU engine would open, or None."""

def default_threads() -> int:
    """Threads a run uses when ``threads`` is None."""

def merge_scan(folder: str | os.PathLike[str], csv: str | os.PathLike[str]) -> str:
    """Merges the scan in ``folder`` into ``csv`` (``casimir merge``)."""

def mean_field_json(density: float, restitution: float, gamma: float = 1.0, boxes: list[float] = ...) -> str:
    """``casimir theory --json`` as text."""

def force(
    box_size: float,
    diameter: float,
    separations: NDArray[np.float64],
    density: float,
    restitution: float,
    kernel: str,
    gamma: float,
    cutoff_scale: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """F2·D/T0 from the full structure factors and their k⁻² part."""

def force_boundary(
    box_size: float,
    diameter: float,
    separations: NDArray[np.float64],
    density: float,
    restitution: float,
    kernel: str,
    gamma: float,
    spacing: float,
    wall: str,
    threads: int | None,
) -> NDArray[np.float64]:
    """F2·D/T0 of the boundary theory (discs with the ``wall`` condition on a grid of ``spacing``)."""

def force_momentum(
    box_size: float,
    diameter: float,
    separations: NDArray[np.float64],
    density: float,
    restitution: float,
    gamma: float,
    spacing: float,
    wall: str,
    duration: float,
    control: str,
    seed: int,
    advection: bool,
    threads: int | None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """F2·D/T0 of the momentum balance and its standard error."""

def force_layers(
    box_size: float,
    diameter: float,
    separations: NDArray[np.float64],
    density: float,
    restitution: float,
    gamma: float,
    spacing: float,
    wall: str,
    duration: float,
    control: str,
    seed: int,
    advection: bool,
    intruder_restitution: float,
    threads: int | None,
) -> list[NDArray[np.float64]]:
    """F2·D/T0 adiabatic and on the cold layers, and the layers' shift, each with its standard error."""

def force_drift_free(
    box_size: float,
    diameter: float,
    separations: NDArray[np.float64],
    density: float,
    restitution: float,
    gamma: float,
    spacing: float,
    wall: str,
    duration: float,
    control: str,
    seed: int,
    advection: bool,
    threads: int | None,
) -> list[NDArray[np.float64]]:
    """F2·D/T0 with and without the centre-of-mass drift, and the drift's share, each with its standard error."""

def drift(
    box_size: float,
    diameter: float,
    separations: NDArray[np.float64],
    density: float,
    restitution: float,
    gamma: float,
    spacing: float,
    wall: str,
    hermite: int | None,
) -> list[NDArray[np.float64]]:
    """The drags (m/t0), the drift energy (e0 a grain) and the drift's quasi-static share of F·D/T0 along, across and together; with `hermite` also the share with the drift's inertia and the drag ratios along and across."""

def structure(k: NDArray[np.float64], density: float, restitution: float, gamma: float) -> list[NDArray[np.float64]]:
    """S_nn (d⁻²), S_nT (e0), S_TT (e0² d²), S_ll, S_tt (e0 d²/m) at |k| (d⁻¹)."""

def cold_layers(
    box_size: float,
    diameter: float,
    separation: float,
    density: float,
    restitution: float,
    gamma: float,
    spacing: float,
    intruder_restitution: float | None,
    sink: float | None,
) -> tuple[list[NDArray[np.float64]], tuple[float, float, float, float]]:
    """x, y (d), free fraction, δn̄ (d⁻²), δT̄ (e0) on the fluid cells; flux, wall length, wall temperature, mean shift."""
