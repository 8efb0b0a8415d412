"""Draws the measured force beside the theories' from the CSVs that
`casimir theory force` wrote and the measured table of docs/force-table.md.

    python3 scripts/force-figure.py --box 60 \
        --series "momentum balance, slip, linear=docs/figures/theory-momentum-slip-l60.csv" \
        --series "momentum balance, slip, advection=docs/figures/theory-momentum-advection-l60.csv" \
        --out docs/figures/theory-momentum-advection-l60.png

Each --series is LABEL=CSV; the CSV's force_momentum (with its
force_momentum_stderr as error bars) is drawn, and the k-sum's force_full
of the first CSV. Needs matplotlib.
"""

import argparse
import csv
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parent.parent


def measured(box: float) -> list[tuple[float, float, float]]:
    """(R, F·D/T0, error) of docs/force-table.md's rows for `box`."""
    rows = []
    for line in (ROOT / "docs" / "force-table.md").read_text().splitlines():
        if not line.startswith(f"| {box:g} |"):
            continue
        cells = [c.strip() for c in line.split("|")]
        mean, err = cells[4].replace("−", "-").split("±")
        rows.append((float(cells[2]), float(mean), float(err)))
    return sorted(rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--box", type=float, required=True, help="box side L (d)")
    parser.add_argument("--series", action="append", required=True, help="LABEL=CSV")
    parser.add_argument("--out", required=True, help="PNG path")
    args = parser.parse_args()
    fig, ax = plt.subplots(figsize=(7, 4.5), dpi=120)
    m = measured(args.box)
    if not m:
        raise SystemExit(f"docs/force-table.md has no rows for L = {args.box:g} d")
    ax.errorbar(*zip(*[(r, f) for r, f, _ in m]), yerr=[e for *_, e in m], fmt="ks",
                capsize=3, label="measured (event engine)")
    first = True
    for spec in args.series:
        label, _, path = spec.rpartition("=")  # the label may hold "="
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
        r = [float(x["separation"]) for x in rows]
        if first:
            ax.plot(r, [float(x["force_full"]) for x in rows], "--", color="0.45", label="k-sum, full S(k)")
            first = False
        ax.errorbar(r, [float(x["force_momentum"]) for x in rows],
                    yerr=[float(x["force_momentum_stderr"]) for x in rows],
                    fmt="o-", capsize=3, label=label)
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel("R / d")
    ax.set_ylabel("F D / T0")
    ax.set_title(f"Force between the intruders, L = {args.box:g} d, n = 0.366, α = 0.8, D = 8 d")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(args.out)


if __name__ == "__main__":
    main()
