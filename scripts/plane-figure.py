"""Draws P_xx through the midline x = L/2 (or, with --plane edge, through
the edge x = 0) less the edge's mean, folded about the line of centres
(|y − L/2|), for several runs, by part (total, kinetic, collisional), and
below it each run's difference from the first; prints each run's
plane_force.csv and the differences of its parts.

    python3 scripts/plane-figure.py --title "L = 60 d, R = 12 d" \
        --series "elastic walls=docs/figures/plane-l60-r12-elastic" \
        --series "inelastic walls=docs/figures/plane-l60-r12-inelastic" \
        --out docs/figures/plane-stress-l60-r12.png

Each --series is LABEL=PREFIX (split at the last =): PREFIX.csv is the
run's plane_stress.csv, PREFIX-force.csv its plane_force.csv and
PREFIX.json its summary.json (p, the run's virial pressure, divides the
stresses). The fold averages two bins; errors combine as if independent.
Needs matplotlib.
"""

import argparse
import csv
import json
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

PARTS = ("total", "kinetic", "collisional")


def folded(prefix: str, plane: str) -> dict:
    """Per part: (|y − L/2|, (P_mid − ⟨P_edge⟩)/p, error)."""
    summary = json.load(open(f"{prefix}.json"))
    p, ly = summary["pressure"], summary["box"][1]
    rows = list(csv.DictReader(open(f"{prefix}.csv")))
    out = {}
    for part in PARTS:
        edge = [float(r[f"{part}_e0_per_d2"]) for r in rows if r["plane"] == "edge"]
        ref = sum(edge) / len(edge)
        bins = {}
        for r in rows:
            if r["plane"] != plane:
                continue
            y = 0.5 * (float(r["y_from_d"]) + float(r["y_to_d"]))
            s, e = float(r[f"{part}_e0_per_d2"]), float(r[f"{part}_stderr_e0_per_d2"])
            bins.setdefault(round(abs(y - 0.5 * ly), 6), []).append(((s - ref) / p, e / p))
        ys = sorted(bins)
        mean = [sum(s for s, _ in bins[k]) / len(bins[k]) for k in ys]
        err = [math.sqrt(sum(e * e for _, e in bins[k])) / len(bins[k]) for k in ys]
        out[part] = (ys, mean, err)
    return out


def forces(prefix: str) -> dict:
    rows = list(csv.DictReader(open(f"{prefix}-force.csv")))
    return {r["part"]: (float(r["force_e0_per_d"]), float(r["force_stderr_e0_per_d"])) for r in rows}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--series", action="append", required=True)
    ap.add_argument("--title", default="")
    ap.add_argument("--ymax", type=float, default=12.0, help="largest |y − L/2| drawn (d)")
    ap.add_argument("--plane", choices=("midline", "edge"), default="midline", help="the plane drawn")
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    runs = [(s.rsplit("=", 1)[0], s.rsplit("=", 1)[1]) for s in a.series]
    data = [(label, folded(prefix, a.plane)) for label, prefix in runs]
    for label, prefix in runs:
        f = forces(prefix)
        print(label, {k: f"{v[0]:+.4f} ± {v[1]:.4f} e0/d" for k, v in f.items()})
    base = forces(runs[0][1])
    for label, prefix in runs[1:]:
        f = forces(prefix)
        print(
            f"{label} − {runs[0][0]}:",
            {k: f"{f[k][0] - base[k][0]:+.4f} ± {math.hypot(f[k][1], base[k][1]):.4f} e0/d" for k in PARTS},
        )
    fig, axes = plt.subplots(2, 3, figsize=(13, 6.5), sharex=True, gridspec_kw={"height_ratios": [2, 1]})
    for j, part in enumerate(PARTS):
        top, bottom = axes[0][j], axes[1][j]
        ys0, m0, e0 = data[0][1][part]
        for i, (label, d) in enumerate(data):
            ys, m, e = d[part]
            keep = [k for k, y in enumerate(ys) if y <= a.ymax]
            top.errorbar(
                [ys[k] for k in keep], [m[k] for k in keep], yerr=[e[k] for k in keep],
                marker="o", ms=3, capsize=2, color=f"C{i}", label=label,
            )
            if i > 0:
                bottom.errorbar(
                    [ys[k] for k in keep], [m[k] - m0[k] for k in keep],
                    yerr=[math.hypot(e[k], e0[k]) for k in keep],
                    marker="o", ms=3, capsize=2, color=f"C{i}", label=f"{label} − {data[0][0]}",
                )
        top.axhline(0.0, color="grey", lw=0.5)
        bottom.axhline(0.0, color="grey", lw=0.5)
        top.set_title(f"{a.title}: {part} P_xx" if a.title else f"{part} P_xx")
        bottom.set_xlabel(f"|y − L/2| on the {a.plane} (d)")
        if j == 0:
            top.set_ylabel(f"(P_xx({a.plane}) − ⟨P_xx(edge)⟩) / p")
            bottom.set_ylabel("difference / p")
            top.legend(fontsize=8)
            bottom.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(a.out, dpi=110)


if __name__ == "__main__":
    main()
