"""The force between two intruders against their separation, measured from
Python on every core and drawn beside the theory.

The paper-l60 scene (L = 60 d, n = 0.366 d⁻², α = 0.8, D = 8 d; Cattuto et
al., PRL 96, 178001 (2006)) at several separations R, each run on a thread
of its own (``casimir.run`` releases the GIL, so the runs go in parallel):
the measured F·D/T0 with its block-averaged standard error against R, and
``casimir.theory.force`` (full structure factors and their k⁻² part).

    pip install ./python matplotlib
    python examples/force_curve.py                       # about 2.5 min on 2 cores
    python examples/force_curve.py --long --jobs 16      # 9 separations × 4 replicas × 10020 t0

Ctrl-C stops every run at its next interval boundary and draws what was
measured so far.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import sys
import threading
import time
from pathlib import Path

import casimir
import numpy as np

SHORT = {"separations": [10.0, 12.0, 14.0, 17.0, 20.0, 25.0], "duration": 4008.0, "replicas": 1}
LONG = {"separations": [9.0, 10.0, 11.0, 12.0, 14.0, 16.0, 20.0, 25.0, 30.0], "duration": 10020.0, "replicas": 4}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument(
        "--long", action="store_true", help="9 separations, 4 replicas of 10020 t0 each (about 40 core-minutes)"
    )
    p.add_argument("--separations", type=float, nargs="+", help="separations R (d), in (D, L − D)")
    p.add_argument("--duration", type=float, help="measured time per replica and separation (t0; windows of 33.4 t0)")
    p.add_argument("--replicas", type=int, help="independent replicas per separation")
    p.add_argument("--jobs", type=int, default=casimir.default_threads(), help="runs at once (default: every core)")
    p.add_argument("--out", type=Path, help="keep each run's folder under OUT/R=<R>/ (default: none kept)")
    p.add_argument("--figure", type=Path, default=Path("force_curve.png"), help="the PNG to write")
    args = p.parse_args()
    plan = dict(LONG if args.long else SHORT)
    for key in ("separations", "duration", "replicas"):
        if getattr(args, key) is not None:
            plan[key] = getattr(args, key)

    base = casimir.Scene.preset("paper-l60", {"run.duration": plan["duration"], "run.replicas": plan["replicas"]})
    scenes = {r: base.set("intruders.separation", r) for r in plan["separations"]}
    (lx, _), d = base.box, base.intruders[0]["diameter"]
    cost = len(scenes) * plan["replicas"] * base.planned_t0
    print(
        f"{len(scenes)} separations × {plan['replicas']} replica(s) × {plan['duration']:g} t0 "
        f"({cost:.0f} t0 of simulated time in all) on {args.jobs} thread(s)",
        file=sys.stderr,
    )

    stop = threading.Event()

    def measure(r: float) -> casimir.Run:
        out = args.out / f"R={r:g}" if args.out else None
        # One thread each: the points are the parallel work.
        return casimir.run(scenes[r], out=out, progress=False, threads=1, stop=stop)

    start = time.monotonic()
    runs: dict[float, casimir.Run] = {}
    with cf.ThreadPoolExecutor(max_workers=args.jobs) as pool:
        futures = {pool.submit(measure, r): r for r in scenes}
        pending = set(futures)
        try:
            while pending:
                done, pending = cf.wait(pending, timeout=0.5)
                for f in done:
                    r = futures[f]
                    runs[r] = f.result()
                    print(
                        f"  R = {r:g} d done ({len(runs)}/{len(scenes)}, {time.monotonic() - start:.0f} s)",
                        file=sys.stderr,
                    )
        except KeyboardInterrupt:
            print("stopping: every run writes what it measured so far", file=sys.stderr)
            stop.set()
            for f in pending:
                f.cancel()
            for f in pending:
                if not f.cancelled():
                    runs[futures[f]] = f.result()
    print(f"measured in {time.monotonic() - start:.0f} s", file=sys.stderr)

    rs = np.array(sorted(r for r in runs if runs[r].summary["force"]))
    if len(rs) == 0:
        print("no force was measured", file=sys.stderr)
        return 1
    forces = [runs[r].summary["force"] for r in rs]
    mean = np.array([f["mean_reduced"] for f in forces])
    err = np.array([f["stderr_reduced"] for f in forces])
    reliable = np.array([f["stderr_reliable"] for f in forces])
    theory = casimir.theory.force(lx, d, rs, density=base.density, restitution=base.restitution)
    grid = np.linspace(d + 1.0, lx / 2, 200)
    curve = casimir.theory.force(lx, d, grid, density=base.density, restitution=base.restitution)

    print(f"{'R/d':>6} {'F·D/T0 measured':>22} {'theory full':>12} {'theory k⁻²':>12} {'windows':>8}")
    for r, m, e, full, k2, f in zip(rs, mean, err, theory.full, theory.k2, forces):
        print(f"{r:6g} {m:+12.3f} ± {e:7.3f} {full:+12.3f} {k2:+12.3f} {f['windows']:8d}")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5), dpi=130)
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.plot(grid, curve.full, color="C0", label="theory, full S(k)")
    ax.plot(grid, curve.k2, color="C0", ls="--", label="theory, k⁻² part")
    ax.errorbar(
        rs[reliable], mean[reliable], err[reliable], fmt="o", color="C3", capsize=3, label="measured ± standard error"
    )
    if (~reliable).any():
        ax.errorbar(
            rs[~reliable],
            mean[~reliable],
            err[~reliable],
            fmt="o",
            mfc="none",
            color="C3",
            capsize=3,
            label="measured (error without plateau: a lower bound)",
        )
    windows = forces[0]["windows"]
    complete = all(runs[r].complete for r in rs)
    ax.set_title(
        f"Force between two intruders, L = {lx:g} d, D = {d:g} d, n = {base.density:.3f} d⁻², α = {base.restitution:g}\n"
        f"event engine, {windows} windows of {base.window:g} t0 per point" + ("" if complete else " (stopped early)"),
        fontsize=9,
    )
    ax.set_xlabel("separation R / d")
    ax.set_ylabel("F·D / T0 (positive: repulsion)")
    ax.set_xlim(d, lx / 2 + 1)
    ax.legend(fontsize=8)
    fig.tight_layout()
    args.figure.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.figure)
    print(f"figure: {args.figure}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
