"""Running scenes: ``run``, ``start``, ``resume`` and the ``Job`` of a run
going in the background.

The engine runs on a thread of its own, outside the GIL: other Python
threads go on while it runs, and several runs can go at once (one per
thread, or several ``start``-ed jobs). The folder a run writes is the one
``casimir run --out DIR`` writes, byte for byte the same results for the
same scene and seed.
"""

from __future__ import annotations

import os
import sys
import tempfile
import threading
from pathlib import Path

from . import _casimir
from ._casimir import Scene
from ._errors import scene_error
from ._io import Run
from ._progress import Display

#: Seconds between two looks at a running job (the longest a Ctrl-C waits
#: before it is seen).
POLL_SECONDS = 0.1

#: Least wall-clock seconds between two checkpoints, as ``casimir run``.
CHECKPOINT_EVERY = 120.0

PathLike = str | os.PathLike[str]


class Job:
    """A run going in the background (from ``casimir.start``).

    Read ``t0_done``, ``t0_planned``, ``fraction`` and ``collisions`` at any
    time; ``stop()`` asks the run to stop at the next interval boundary (at
    most 1 t0 of simulated time away: what was measured is written, summary
    ``complete: false``); ``wait()`` waits for the end and returns the
    ``Run``.
    """

    def __init__(self, handle: _casimir.RunHandle, scene: Scene, keep: tempfile.TemporaryDirectory[str] | None):
        self._handle = handle
        self._keep = keep
        self.scene = scene

    @property
    def path(self) -> Path:
        """The run folder (temporary for a run started without ``out``)."""
        return Path(self._handle.path)

    @property
    def t0_done(self) -> float:
        """Simulated time done per replica, equilibration included (t0)."""
        return self._handle.t0_done

    @property
    def t0_planned(self) -> float:
        """Simulated time planned per replica, equilibration included (t0)."""
        return self._handle.t0_planned

    @property
    def fraction(self) -> float:
        """``t0_done / t0_planned``, from 0 to 1."""
        planned = self._handle.t0_planned
        return min(self._handle.t0_done / planned, 1.0) if planned > 0 else 1.0

    @property
    def collisions(self) -> int:
        """Grain–grain collisions so far (all replicas)."""
        return self._handle.collisions

    @property
    def elapsed(self) -> float:
        """Wall-clock seconds since the start."""
        return self._handle.elapsed

    @property
    def done(self) -> bool:
        """Whether the run has ended (finished, stopped or failed)."""
        return self._handle.done

    def stop(self) -> None:
        """Asks the run to stop at the next interval boundary; it then writes
        what it measured (``wait()`` returns it, ``complete`` False)."""
        self._handle.stop()

    def wait(
        self,
        timeout: float | None = None,
        progress: bool = False,
        stop: threading.Event | None = None,
    ) -> Run | None:
        """Waits for the run to end and returns its ``Run``.

        Args:
            timeout: give up after this many seconds and return None (the
                run goes on); None waits for the end.
            progress: show the progress (tqdm, else a line on stderr).
            stop: an event that, once set, stops the run as ``stop()`` does
                (for runs waited for on several threads).

        Raises:
            KeyboardInterrupt: on Ctrl-C, after the run stopped and wrote
                what it measured; the exception's ``run`` attribute holds
                that partial ``Run``. A second Ctrl-C while it stops raises
                at once (the run finishes writing in the background).
            SceneError, OSError, RunError: what stopped the run.
        """
        display = Display(self.t0_planned, f"casimir {self.scene.name}") if progress else None
        h = self._handle
        start = h.elapsed
        try:
            while not h.wait(POLL_SECONDS):
                if display is not None:
                    display.update(h.t0_done, h.collisions, h.elapsed)
                if stop is not None and stop.is_set() and not h.stopping:
                    h.stop()
                if timeout is not None and h.elapsed - start >= timeout:
                    return None
            if display is not None:
                display.update(h.t0_done, h.collisions, h.elapsed)
        except KeyboardInterrupt as interrupt:
            if display is not None:
                display.close()
                display = None
            h.stop()
            print("\nstopping: writing what was measured so far (Ctrl-C again to stop waiting)", file=sys.stderr)
            while not h.wait(POLL_SECONDS):
                pass
            interrupt.run = self._result()  # type: ignore[attr-defined]
            raise
        finally:
            if display is not None:
                display.close()
        return self._result()

    def _result(self) -> Run:
        try:
            self._handle.result()
        except BaseException:
            if self._keep is not None:
                self._keep.cleanup()
            raise
        return Run(self.path, _keep=self._keep)

    def __del__(self) -> None:
        # A run into a temporary folder that nobody holds any more could
        # only waste its cores: it is stopped (a run with `out` goes on).
        handle = getattr(self, "_handle", None)
        if handle is not None and self._keep is not None and not handle.done:
            handle.stop()

    def __repr__(self) -> str:
        state = "ended" if self.done else f"{self.t0_done:.1f} of {self.t0_planned:.1f} t0"
        return f"Job({self.scene.name!r}, {str(self.path)!r}: {state})"


def _out_dir(out: PathLike | None) -> tuple[Path, tempfile.TemporaryDirectory[str] | None]:
    if out is not None:
        return Path(out), None
    keep = tempfile.TemporaryDirectory(prefix="casimir-run-")
    return Path(keep.name), keep


def start(
    scene: Scene,
    out: PathLike | None = None,
    threads: int | None = None,
    *,
    checkpoint_every: float = CHECKPOINT_EVERY,
) -> Job:
    """Starts ``scene`` in the background and returns its ``Job`` at once.

    The arguments are those of ``casimir.run``. Bad input that the scene
    alone shows raises ``SceneError`` here; what the engine finds (no GPU
    adapter, say) is raised by ``Job.wait()``.
    """
    if not isinstance(scene, Scene):
        raise TypeError(f"scene must be a casimir.Scene, got {type(scene).__name__}")
    path, keep = _out_dir(out)
    try:
        handle = _casimir.start(scene, path, threads=threads, checkpoint_every=checkpoint_every)
    except BaseException:
        if keep is not None:
            keep.cleanup()
        raise
    return Job(handle, scene, keep)


def run(
    scene: Scene,
    out: PathLike | None = None,
    progress: bool = True,
    threads: int | None = None,
    *,
    checkpoint_every: float = CHECKPOINT_EVERY,
    stop: threading.Event | None = None,
) -> Run:
    """Runs ``scene`` on the engine it names and returns its ``Run``.

    The engine runs outside the GIL, so other Python threads go on (and
    several runs can go at once on several threads).

    Args:
        scene: the scene (``Scene.preset``, ``Scene.from_file``, ...).
        out: the output folder, written exactly as ``casimir run --out OUT``
            writes it (summary.json, force.csv, force_histogram.csv,
            scene.toml, figures, checkpoints, ...). None: a temporary folder,
            removed when the returned ``Run`` is.
        progress: show the progress: simulated time done of the time planned
            (t0), collisions per second and the time left, as a tqdm bar when
            tqdm is installed, else one line on stderr; also prints the
            scene's advice (``note:`` lines) as the command line does.
        threads: threads for the event engine's replicas (None: every core
            this process may use). The results do not depend on it.
        checkpoint_every: least wall-clock seconds between two checkpoints
            (``casimir run --checkpoint-every``).
        stop: an event that, once set, stops the run at the next interval
            boundary; ``run`` then returns what was measured (``complete``
            False), as it does for ``Job.stop()``.

    Raises:
        KeyboardInterrupt: on Ctrl-C, after the run stopped at the next
            interval boundary and wrote what it measured (summary
            ``complete: false``), as the command line does; the exception's
            ``run`` attribute holds that partial ``Run``.
        SceneError: bad input (a ``ValueError``), naming the key.
        RunError: the run could not go on (no GPU adapter for a scene with
            ``run.engine = "gpu"``, say).
    """
    job = start(scene, out, threads, checkpoint_every=checkpoint_every)
    if progress:
        for line in scene.advice:
            print(f"note: {line}", file=sys.stderr)
    result = job.wait(progress=progress, stop=stop)
    assert result is not None
    return result


def resume(
    out: PathLike,
    overrides: dict[str, object] | list[str] | None = None,
    progress: bool = True,
    threads: int | None = None,
    *,
    checkpoint_every: float = CHECKPOINT_EVERY,
    stop: threading.Event | None = None,
) -> Run:
    """Continues the stopped or killed run in ``out`` from its checkpoint,
    with the folder's scene.toml, as ``casimir run --resume OUT`` does.

    ``overrides`` (a dict ``{key: value}`` or ``"key=value"`` strings) may
    lengthen ``run.duration`` to extend a finished run. The other arguments
    are those of ``casimir.run``.
    """
    path = Path(out)
    toml = path / "scene.toml"
    if not toml.is_file():
        raise scene_error("--resume", f"{path} has no scene.toml: not a run folder")
    scene = Scene.from_file(toml, overrides)
    handle = _casimir.start(scene, path, threads=threads, checkpoint_every=checkpoint_every, resume=True)
    job = Job(handle, scene, None)
    result = job.wait(progress=progress, stop=stop)
    assert result is not None
    return result
