#!/usr/bin/python3
"""Draws docs/paper-damping.png from docs/paper-damping.csv: the 480-triplet scene's final
packing fraction phi and coordination number z against the cohesion epsilon, for each damping
(restitution e = 0.5; the paper's gamma_n = 5e-4 s with Eq. 5 clamped; Eq. 5 as printed) beside
the paper's values (its epsilon = 0, 25, 50 at our 0, 15.5, 31 zJ, docs/validation.md "The unit
of epsilon"). One marker per run; the line joins the means over seeds.

    /usr/bin/python3 scripts/paper_damping.py [docs/paper-damping.csv] [docs/paper-damping.png]

The paper's values are read with the parenthesised digit as a last digit (0.54(8) = 0.548,
9.3(7) = 9.37); read as an uncertainty (0.54 +- 0.08) they move by less than 0.01 in phi and 0.1
in z.
Needs matplotlib (Debian: python3-matplotlib).
"""
import csv
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

STYLE = {  # damping -> (label, colour, marker)
    "paper": ("the paper", "black", "s"),
    "restitution": ("restitution e = 0.5", "tab:blue", "o"),
    "clamped": ("paper's $\\gamma_n$, Eq. 5 clamped", "tab:green", "^"),
    "printed": ("paper's $\\gamma_n$, Eq. 5 as printed", "tab:red", "v"),
}


def read(path):
    runs = defaultdict(list)  # damping -> [(epsilon, phi, z)]
    with open(path, newline="") as f:
        for r in csv.DictReader(line for line in f if not line.startswith("#")):
            if r["damping"] not in STYLE:
                sys.exit(f"paper_damping: unknown damping '{r['damping']}' in {path}; "
                         f"expected one of {', '.join(STYLE)}")
            runs[r["damping"]].append((float(r["epsilon_zJ"]), float(r["phi"]), float(r["z"])))
    return runs


def main(argv):
    src = argv[1] if len(argv) > 1 else "docs/paper-damping.csv"
    dst = argv[2] if len(argv) > 2 else "docs/paper-damping.png"
    runs = read(src)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
    for damping, (label, colour, marker) in STYLE.items():
        rows = runs.get(damping, [])
        if not rows:
            continue
        for ax, col in zip(axes, (1, 2)):
            ax.plot([r[0] for r in rows], [r[col] for r in rows], marker, color=colour,
                    markerfacecolor="none", label=label)
            eps = sorted({r[0] for r in rows})
            means = [sum(r[col] for r in rows if r[0] == e) / sum(1 for r in rows if r[0] == e) for e in eps]
            ax.plot(eps, means, "-", color=colour, alpha=0.6)
    axes[0].set_ylabel("packing fraction $\\phi$")
    axes[1].set_ylabel("coordination number z")
    for ax in axes:
        ax.set_xlabel("$\\epsilon$ [zJ] (paper's 0, 25, 50 at 0, 15.5, 31)")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="lower left")
    fig.suptitle("480 triplets, 3.5 ms or until relaxed: the damping against the paper", fontsize=10)
    fig.tight_layout()
    fig.savefig(dst, dpi=110)
    print(f"paper_damping: wrote {dst}")


if __name__ == "__main__":
    main(sys.argv)
