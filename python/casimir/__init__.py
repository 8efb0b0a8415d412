"""Driven granular fluids and the fluctuation-induced force between intruders.

Inelastic hard disks kept hot by a random bath, and large immobile intruders
in them, simulated by an exact event-driven engine (CPU) or a time-stepped
engine (GPU), with the mean-field and fluctuating-hydrodynamics theory
beside the measurements. The Python face of the ``casimir`` command line:

- ``Scene.preset(name)``, ``Scene.from_file(path)``, ``Scene.from_toml(text)``;
  ``scene.set(key, value)`` (the keys and rules of ``--set key=value``).
- ``run(scene, out=None, progress=True, threads=None)`` runs a scene on the
  engine it names and returns a ``Run``; ``start(...)`` runs it in the
  background and returns a ``Job``; ``resume(out)`` continues a stopped run.
- ``load(path)`` reads a run folder into a ``Run``; ``load_scan(path)`` reads
  a scan (``casimir scan``) as its merged table.
- ``casimir.theory``: ``mean_field``, ``force``, ``structure``, ``cold_layers``.
- Bad input raises ``SceneError`` (a ``ValueError``) with the command line's
  one-line message, naming the key; a run that cannot go on (no GPU
  adapter, say) raises ``RunError`` (a ``RuntimeError``).

Units (docs/model.md): lengths in d (the grain diameter), masses in m (the
grain mass), times in t0 = (m d²/Γ)^(1/3) and energies in
e0 = (m d² Γ²)^(1/3) for a bath of intensity Γ; without a bath the initial
temperature is the energy unit.
"""

from __future__ import annotations

from . import theory
from ._casimir import (
    PRESET_NAMES,
    RunError,
    Scene,
    SceneError,
    __version__,
    default_threads,
    gpu_adapter,
)
from ._io import Frame, Run, load, load_scan
from ._run import Job, resume, run, start

__all__ = [
    "PRESET_NAMES",
    "Frame",
    "Job",
    "Run",
    "RunError",
    "Scene",
    "SceneError",
    "__version__",
    "default_threads",
    "gpu_adapter",
    "load",
    "load_scan",
    "resume",
    "run",
    "start",
    "theory",
]
