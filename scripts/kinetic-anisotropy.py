"""The kinetic stress about two intruders from field maps (fields.csv of
`casimir run` with `observe.grid`): the anisotropy (P_θθ − P_rr)/(mean of
the two) against the distance from the circle of closest approach, in
three sectors of the angle ψ from the other intruder (ψ < 30°: facing the
gap; 30–90°; beyond 90°: outside), folded over the two intruders and the
line of centres, each cell weighted by its free fraction.

    python3 scripts/kinetic-anisotropy.py --box 60 --separation 12 --diameter 8 \\
        --fields "elastic walls=runs/f12-a1.0/fields.csv" \\
        --fields "inelastic walls=runs/f12-a0.8/fields.csv" \\
        --table docs/figures/kinetic-anisotropy-l60-r12.csv \\
        --out docs/figures/kinetic-anisotropy-l60-r12.png

Each --fields is LABEL=PATH (split at the last =). The intruders sit at
(L/2 ∓ R/2, L/2). The table holds each label's bins (sector, r − a in d,
free area in cells, P_rr, P_θθ in e0/d², anisotropy, n in d⁻², T in e0).
Needs matplotlib.
"""

import argparse
import csv
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

SECTORS = [(0.0, 30.0, "ψ < 30° (gap)"), (30.0, 90.0, "30° ≤ ψ < 90°"), (90.0, 180.1, "ψ ≥ 90° (outside)")]
DR = 0.5
REACH = 3.0


def polar(path: str, box: float, sep: float, diameter: float) -> dict:
    """{(sector, ring): [weight, Σ w P_rr, Σ w P_θθ, Σ w n, Σ w T]}."""
    centres = [(0.5 * (box - sep), 0.5 * box), (0.5 * (box + sep), 0.5 * box)]
    a = 0.5 * (diameter + 1.0)
    bins: dict = {}
    for r in csv.DictReader(open(path)):
        pxx = float(r["pxx_kinetic_e0_per_d2"])
        w = float(r["free_fraction"])
        if not w > 0 or math.isnan(pxx):
            continue
        pyy, pxy = float(r["pyy_kinetic_e0_per_d2"]), float(r["pxy_kinetic_e0_per_d2"])
        n, t = float(r["density_per_d2"]), float(r["temperature_e0"])
        x, y = float(r["x_d"]), float(r["y_d"])
        for k, (cx, cy) in enumerate(centres):
            dx, dy = x - cx, y - cy
            rr = math.hypot(dx, dy)
            if not 0.0 <= rr - a < REACH:
                continue
            th = math.atan2(dy, dx)
            toward = 0.0 if k == 0 else math.pi
            psi = math.degrees(abs((th - toward + math.pi) % (2 * math.pi) - math.pi))
            sector = next(i for i, (lo, hi, _) in enumerate(SECTORS) if lo <= psi < hi)
            c, s = math.cos(th), math.sin(th)
            prr = pxx * c * c + pyy * s * s + 2 * pxy * s * c
            ptt = pxx * s * s + pyy * c * c - 2 * pxy * s * c
            acc = bins.setdefault((sector, int((rr - a) // DR)), [0.0] * 5)
            for i, v in enumerate((1.0, prr, ptt, n, t)):
                acc[i] += w * v
    return bins


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--fields", action="append", required=True)
    ap.add_argument("--box", type=float, required=True)
    ap.add_argument("--separation", type=float, required=True)
    ap.add_argument("--diameter", type=float, required=True)
    ap.add_argument("--table", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--title", default="")
    a = ap.parse_args()
    runs = []
    for f in a.fields:
        label, path = f.rsplit("=", 1)
        runs.append((label, polar(path, a.box, a.separation, a.diameter)))
    with open(a.table, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["label", "sector", "r_minus_a_from_d", "r_minus_a_to_d", "free_cells", "p_rr_e0_per_d2",
                    "p_tt_e0_per_d2", "anisotropy", "density_per_d2", "temperature_e0"])
        for label, bins in runs:
            for (sec, ring), (wt, prr, ptt, n, t) in sorted(bins.items()):
                prr, ptt = prr / wt, ptt / wt
                w.writerow([label, SECTORS[sec][2], ring * DR, (ring + 1) * DR, f"{wt:.2f}", f"{prr:.5f}",
                            f"{ptt:.5f}", f"{(ptt - prr) / (0.5 * (ptt + prr)):.5f}", f"{n / wt:.5f}",
                            f"{t / wt:.5f}"])
    fig, ax = plt.subplots(figsize=(7, 4.5))
    styles = ["-", "--", ":"]
    for i, (label, bins) in enumerate(runs):
        for sec, (_, _, name) in enumerate(SECTORS):
            pts = sorted((ring, v) for (s, ring), v in bins.items() if s == sec)
            xs = [(ring + 0.5) * DR for ring, _ in pts]
            ys = [(v[2] - v[1]) / (0.5 * (v[1] + v[2])) for _, v in pts]
            ax.plot(xs, ys, styles[sec], marker="o", ms=3, color=f"C{i}", label=f"{label}, {name}")
    ax.axhline(0.0, color="grey", lw=0.8)
    ax.set_xlabel("r − a: distance from the circle of closest approach (d)")
    ax.set_ylabel("kinetic anisotropy (P_θθ − P_rr) / mean")
    ax.set_title(a.title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(a.out, dpi=110)


if __name__ == "__main__":
    main()
