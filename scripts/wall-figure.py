"""Draws the intruders' wall stress σ(ψ)/p of several runs against the
angle ψ from the direction of the other intruder (0: facing the gap),
folded over the two intruders and the line of centres, and below it each
run's difference from the first.

    python3 scripts/wall-figure.py --title "L = 60 d, R = 12 d" \
        --series "elastic walls=docs/figures/wall-l60-r12-elastic" \
        --series "inelastic walls=docs/figures/wall-l60-r12-inelastic" \
        --out docs/figures/wall-profile-l60-r12.png

Each --series is LABEL=PREFIX (split at the last =): PREFIX.csv is the run's wall_profile.csv
and PREFIX.json its summary.json (p, the run's virial pressure, divides
σ). The fold averages four bins; its error bars combine theirs as if
independent. Needs matplotlib.
"""

import argparse
import csv
import json
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def folded(prefix: str) -> tuple[list[float], list[float], list[float]]:
    """(ψ, σ/p, error) of a run, ψ in [0, 180] degrees."""
    p = json.load(open(f"{prefix}.json"))["pressure"]
    rows = list(csv.DictReader(open(f"{prefix}.csv")))
    centres = {}
    for r in rows:
        theta = 0.5 * (float(r["theta_from_deg"]) + float(r["theta_to_deg"]))
        # Intruder 0 faces the gap at θ = 0, intruder 1 at θ = 180°.
        toward = 0.0 if r["intruder"] == "0" else 180.0
        psi = abs((theta - toward + 180.0) % 360.0 - 180.0)
        s, e = float(r["stress_e0_per_d2"]), float(r["stress_stderr_e0_per_d2"])
        centres.setdefault(round(psi, 6), []).append((s / p, e / p))
    psi = sorted(centres)
    mean = [sum(s for s, _ in centres[k]) / len(centres[k]) for k in psi]
    err = [math.sqrt(sum(e * e for _, e in centres[k])) / len(centres[k]) for k in psi]
    return psi, mean, err


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--series", action="append", required=True)
    ap.add_argument("--title", default="")
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    runs = [(s.rsplit("=", 1)[0], folded(s.rsplit("=", 1)[1])) for s in a.series]
    fig, (top, bottom) = plt.subplots(
        2, 1, figsize=(7, 6.5), sharex=True, gridspec_kw={"height_ratios": [2, 1]}
    )
    for i, (label, (psi, m, e)) in enumerate(runs):
        top.errorbar(psi, m, yerr=e, marker="o", ms=3, capsize=2, color=f"C{i}", label=label)
    top.set_ylabel("wall stress σ / p")
    top.set_title(a.title)
    top.legend()
    top.grid(alpha=0.3)
    _, (psi0, m0, e0) = runs[0]
    for i, (label, (psi, m, e)) in enumerate(runs[1:], start=1):
        d = [x - y for x, y in zip(m, m0)]
        de = [math.hypot(x, y) for x, y in zip(e, e0)]
        bottom.errorbar(
            psi, d, yerr=de, marker="o", ms=3, capsize=2, color=f"C{i}",
            label=f"{label} − {runs[0][0]}",
        )
    bottom.axhline(0.0, color="grey", lw=0.8)
    bottom.set_xlabel("ψ: angle from the direction of the other intruder (degrees)")
    bottom.set_ylabel("difference of σ / p")
    bottom.legend()
    bottom.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(a.out, dpi=110)


if __name__ == "__main__":
    main()
