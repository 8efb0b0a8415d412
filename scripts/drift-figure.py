"""Draws the kinetic and the total P_xx through the midline x = L/2 and the
edge x = 0, each less the edge's mean and over the run's virial pressure
p, folded about the line of centres (|y − L/2| up to L/2), for several
runs: the centre-of-mass drift's flow, blocked by the row of intruders on
the line y = L/2, shows as a deficit at the axis and an excess between
the rows, on both planes.

    python3 scripts/drift-figure.py --title "L = 60 d, elastic walls" \
        --series "R = 20 d, drift=docs/figures/plane-l60-r20-elastic" \
        --series "R = 20 d, drift removed=docs/figures/drift-l60-r20-elastic" \
        --out docs/figures/drift-stress-l60.png

Each --series is LABEL=PREFIX (split at the last =): PREFIX.csv is the
run's plane_stress.csv and PREFIX.json its summary.json. The fold
averages two bins; errors combine as if independent. Needs matplotlib.
"""

import argparse
import csv
import json
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

PLANES = ("midline", "edge")
PARTS = ("kinetic", "total")


def folded(prefix: str, plane: str, part: str):
    """(|y − L/2|, (P_plane − ⟨P_edge⟩)/p, error) for one plane and part."""
    summary = json.load(open(f"{prefix}.json"))
    p, ly = summary["pressure"], summary["box"][1]
    rows = list(csv.DictReader(open(f"{prefix}.csv")))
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
    return ys, mean, err


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--series", action="append", required=True)
    ap.add_argument("--title", default="")
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    runs = [(s.rsplit("=", 1)[0], s.rsplit("=", 1)[1]) for s in a.series]
    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    for i, part in enumerate(PARTS):
        for j, plane in enumerate(PLANES):
            ax = axes[i][j]
            for k, (label, prefix) in enumerate(runs):
                ys, m, e = folded(prefix, plane, part)
                ax.errorbar(ys, m, yerr=e, marker="o", ms=2, capsize=1.5, lw=1, color=f"C{k}", label=label)
            ax.axhline(0.0, color="grey", lw=0.5)
            title = f"{part} P_xx, {plane}"
            ax.set_title(f"{a.title}: {title}" if a.title else title)
            if i == 1:
                ax.set_xlabel(f"|y − L/2| on the {plane} (d)")
            if j == 0:
                ax.set_ylabel("(P_xx − ⟨P_xx(edge)⟩) / p")
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(a.out, dpi=110)


if __name__ == "__main__":
    main()
