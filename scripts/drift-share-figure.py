"""Draws the centre-of-mass drift's share of the force, F·D/T0 with the
drift less without it, against the separation R: the exact engine's
(bath.remove_drift, docs/force-table.md, last section), the sampled
momentum balance's (`casimir theory force --method momentum --wall
free-slip --advection --remove-drift`) and the quasi-static share of
`theory::boundary::drift::drift_share` on three grids (`casimir theory
drift --box 60 --from 12 --to 24 --step 4 --wall free-slip`, and
`--wall no-slip` with `--spacing 0.5` and 1; the same at L = 80 d), and
the share with the drift flow's inertia (`--inertia`, free slip and no
slip at h = 1 d). The lower row is the drift energy: measured, and the
Stokes drag's and the inertial drag's on both walls.

    python3 scripts/drift-share-figure.py \
        --data docs/figures/drift-share.csv --out docs/figures/drift-share.png

The data file has one row per (box, separation); an empty cell is a
point not computed (or a solve that did not converge). Needs matplotlib.
"""

import argparse
import csv

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def column(rows, name):
    """(R, value) of the rows where `name` is given."""
    return [(float(r["separation"]), float(r[name])) for r in rows if r[name]]


def with_errors(rows, name):
    """(R, value, error) of the rows where `name` is given."""
    return [
        (float(r["separation"]), float(r[name]), float(r[f"{name}_stderr"]))
        for r in rows
        if r[name]
    ]


def errorbars(ax, rows, series):
    """Each (column, label, marker, colour, shift in R) of `series` that
    `rows` give, with its standard error; the shift keeps the markers at
    one R apart."""
    for name, label, marker, colour, shift in series:
        pts = with_errors(rows, name)
        if pts:
            r, v, e = zip(*pts)
            ax.errorbar(
                [x + shift for x in r], v, yerr=e, fmt=marker, color=colour,
                capsize=3, label=label,
            )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", required=True)
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    rows = list(csv.DictReader(open(args.data)))
    boxes = sorted({float(r["box"]) for r in rows})
    fig, grid = plt.subplots(
        2, len(boxes), figsize=(5.2 * len(boxes) + 2.6, 8.0), sharey="row", sharex="col",
        squeeze=False,
    )
    axes, lower = grid[0], grid[1]
    for ax, box in zip(lower, boxes):
        mine = [r for r in rows if float(r["box"]) == box]
        for name, label, style, colour in [
            ("energy_free_slip_stokes", "Stokes drag, free slip", "-", "tab:gray"),
            ("energy_no_slip_stokes", "Stokes drag, no slip", ":", "tab:gray"),
            ("energy_free_slip_inertial", "inertial drag, free slip", "-", "tab:purple"),
            ("energy_no_slip_inertial", "inertial drag, no slip", ":", "tab:purple"),
        ]:
            pts = column(mine, name)
            if pts:
                ax.plot(*zip(*pts), style, color=colour, marker=".", label=label)
        errorbars(ax, mine, [
            ("energy_elastic", "measured, elastic walls", "s", "tab:blue", 0.0),
            ("energy_inelastic", "measured, α_w = 0.8", "o", "tab:red", 0.3),
        ])
        ax.set_xlabel("R (d)")
        ax.grid(alpha=0.3)
    lower[0].set_ylabel("drift energy ½m⟨U²⟩ (e0 a grain)")
    handles, labels = lower[0].get_legend_handles_labels()
    lower[-1].legend(handles, labels, fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    for ax, box in zip(axes, boxes):
        mine = [r for r in rows if float(r["box"]) == box]
        for name, label, style in [
            ("quasi_free_slip_h1", "quasi-static, free slip, h = 1 d", "-"),
            ("quasi_no_slip_h05", "quasi-static, no slip, h = 0.5 d", "--"),
            ("quasi_no_slip_h1", "quasi-static, no slip, h = 1 d", ":"),
        ]:
            pts = column(mine, name)
            if pts:
                ax.plot(*zip(*pts), style, color="tab:gray", marker=".", label=label)
        for name, label, style in [
            ("inertial_free_slip_h1", "with inertia, free slip, h = 1 d", "-"),
            ("inertial_no_slip_h1", "with inertia, no slip, h = 1 d", ":"),
        ]:
            pts = column(mine, name)
            if pts:
                ax.plot(*zip(*pts), style, color="tab:purple", marker=".", label=label)
        errorbars(ax, mine, [
            ("sampled", "sampled balance, free slip, h = 1 d", "^", "tab:green", -0.3),
            ("measured_elastic", "measured, elastic walls", "s", "tab:blue", 0.0),
            ("measured_inelastic", "measured, α_w = 0.8", "o", "tab:red", 0.3),
        ])
        ax.axhline(0.0, color="black", linewidth=0.6)
        ax.set_title(f"L = {box:g} d, D = 8 d, n = 0.366 d⁻², α = 0.8")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("the drift's share of F·D/T0")
    # The first panel holds every series; the legends stand right of the
    # rows, where no curve runs under them.
    handles, labels = axes[0].get_legend_handles_labels()
    axes[-1].legend(handles, labels, fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    fig.tight_layout()
    fig.savefig(args.out, dpi=130)


if __name__ == "__main__":
    main()
