#!/usr/bin/python3
"""Draws the figures of Ferraz, "Random packing dynamics of Sigma2v(2pi/3)-triplets" (figs. 3-11)
from the CSV files of a packing run (formats: docs/outputs.md), as PNGs, plus one picture of the
final packing.

usage: plot_figures.py [--out FIGDIR] [--summary summary.csv] [--strict] RUNDIR [RUNDIR ...]

Each RUNDIR holds series.csv, rdf.csv, g6.csv, zeta_n.csv, zeta_lj.csv and final_spheres.csv of
one realization; several RUNDIRs are overlaid (one curve each, labelled by the folder name).
--summary names the table over runs at several epsilon (columns epsilon, phi_mean, phi_err,
z_mean, z_err) for figures 10 and 11. A missing input skips its figure with a note, or fails the
run with --strict. Needs python3, numpy and matplotlib (Debian: python3-matplotlib).
"""
import argparse
import os
import sys

import matplotlib

matplotlib.use("Agg")  # no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import EllipseCollection  # noqa: E402

UM = 1e6  # metres -> micrometres for the axes
MS = 1e3  # seconds -> milliseconds


class MissingInput(Exception):
    pass


def read_csv(path, required):
    if not os.path.isfile(path):
        raise MissingInput(f"{path} not found")
    data = np.atleast_1d(np.genfromtxt(path, delimiter=",", names=True, dtype=float, encoding="utf-8"))
    names = data.dtype.names or ()
    missing = [c for c in required if c not in names]
    if missing:
        raise MissingInput(f"{path} lacks column(s) {', '.join(missing)} (has {', '.join(names)})")
    return data


def label_of(d):
    return os.path.basename(os.path.normpath(d)) or d


class WriteFailed(Exception):
    pass


def save(fig, out, name, written):
    """Writes the figure to a temporary file and renames it into place: a full disk or a kill
    leaves the old PNG or the new one, never a cut-off file, and a failed write is an error."""
    path = os.path.join(out, name)
    tmp = path + ".tmp"
    fig.tight_layout()
    try:
        fig.savefig(tmp, dpi=120, format="png")
        os.replace(tmp, path)
    except OSError as e:
        try:
            os.remove(tmp)
        except OSError:
            pass
        raise WriteFailed(f"writing {path} failed ({e.strerror or e})") from e
    finally:
        plt.close(fig)
    written.append(path)


def series_figure(runs, out, written, column, ylabel, name, title, logy=False):
    fig, ax = plt.subplots(figsize=(6, 4))
    for d in runs:
        s = read_csv(os.path.join(d, "series.csv"), ["t", column])
        y = s[column]
        if logy:
            keep = y > 0
            ax.semilogy(s["t"][keep] * MS, y[keep], label=label_of(d))
        else:
            ax.plot(s["t"] * MS, y, label=label_of(d))
    ax.set_xlabel("t [ms]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    if len(runs) > 1:
        ax.legend(fontsize="small")
    save(fig, out, name, written)


def rdf_figure(runs, out, written):
    fig, ax = plt.subplots(figsize=(6, 4))
    for d in runs:
        g = read_csv(os.path.join(d, "rdf.csv"), ["r", "g"])
        ax.plot(g["r"] * UM, g["g"], label=label_of(d))
    # The paper's peaks: small-small contact, the intra-triplet bond, small-large, large-large.
    for r, what in ((0.20, "a-a"), (0.225, "bond d"), (0.30, "a-b"), (0.40, "b-b")):
        ax.axvline(r, color="grey", lw=0.6, ls="--")
        ax.text(r, 0.98, what, rotation=90, va="top", ha="right", fontsize="x-small",
                color="grey", transform=ax.get_xaxis_transform())
    ax.set_xlabel("r [µm]")
    ax.set_ylabel("g(r)")
    ax.set_title("Fig. 6: radial distribution of primary-sphere centres")
    if len(runs) > 1:
        ax.legend(fontsize="small")
    save(fig, out, "fig06_rdf.png", written)


def g6_figure(runs, out, written):
    fig, ax = plt.subplots(figsize=(6, 4))
    for d in runs:
        g = read_csv(os.path.join(d, "g6.csv"), ["r", "G6"])
        ok = np.isfinite(g["G6"])
        ax.plot(g["r"][ok] * UM, g["G6"][ok], label=label_of(d))
    ax.axhline(0.5, color="grey", lw=0.6, ls="--")
    ax.text(0.99, 0.5, "crystal-like above 0.5", ha="right", va="bottom", fontsize="x-small",
            color="grey", transform=ax.get_yaxis_transform())
    ax.set_xlabel("r [µm]")
    ax.set_ylabel("G$_6$(r)")
    ax.set_title("Fig. 7: bond-orientational correlation (l = 6)")
    if len(runs) > 1:
        ax.legend(fontsize="small")
    save(fig, out, "fig07_g6.png", written)


def histogram_figure(runs, out, written, file, symbol, name, title):
    fig, ax = plt.subplots(figsize=(6, 4))
    for d in runs:
        h = read_csv(os.path.join(d, file), ["bin_lo", "bin_hi", "count"])
        total = h["count"].sum()
        width = h["bin_hi"] - h["bin_lo"]
        density = h["count"] / (total * width) if total > 0 else h["count"]
        ax.stairs(density, np.append(h["bin_lo"], h["bin_hi"][-1]), label=label_of(d))
    ax.set_xlabel(symbol)
    ax.set_ylabel("probability density")
    ax.set_title(title)
    if len(runs) > 1:
        ax.legend(fontsize="small")
    save(fig, out, name, written)


def epsilon_figure(summary, out, written, column, ylabel, name, title):
    s = read_csv(summary, ["epsilon", f"{column}_mean", f"{column}_err"])
    order = np.argsort(s["epsilon"])
    eps, mean, err = s["epsilon"][order], s[f"{column}_mean"][order], s[f"{column}_err"][order]
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.errorbar(eps, mean, yerr=err, fmt="o", capsize=3, label="runs (mean ± s.e.)")
    if len(eps) >= 2:
        slope, intercept = np.polyfit(eps, mean, 1)
        ax.plot(eps, slope * eps + intercept, "--", lw=0.8, label=f"linear fit, slope {slope:.3g}")
    ax.set_xlabel("ε (unit as stated by the run)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(fontsize="small")
    save(fig, out, name, written)


def packing_figure(run, out, written):
    s = read_csv(os.path.join(run, "final_spheres.csv"), ["x", "y", "z", "r", "id"])
    order = np.argsort(s["y"])[::-1]  # far spheres first, near ones drawn over them
    x, z, r, ids = s["x"][order] * UM, s["z"][order] * UM, s["r"][order] * UM, s["id"][order]
    pad = float(r.max()) if len(r) else 0.0
    xext = float(x.max() - x.min()) + 2 * pad if len(r) else 1.0
    zext = float(z.max() - z.min()) + 2 * pad if len(r) else 1.0
    fig, ax = plt.subplots(figsize=(6, min(12.0, max(3.0, 6 * zext / max(xext, 1e-30)))))
    colours = plt.get_cmap("tab20")((ids.astype(int) % 20) / 19.0)
    coll = EllipseCollection(2 * r, 2 * r, np.zeros_like(r), units="xy", offsets=np.column_stack([x, z]),
                             offset_transform=ax.transData, facecolors=colours, edgecolors="k", linewidths=0.2)
    ax.add_collection(coll)
    ax.set_xlim(float(x.min()) - pad, float(x.max()) + pad)
    ax.set_ylim(float(z.min()) - pad, float(z.max()) + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x [µm]")
    ax.set_ylabel("z [µm]")
    ax.set_title(f"Final packing, side view (y into the page)\n{label_of(run)}: {len(np.unique(ids))} particles")
    save(fig, out, "final_packing.png", written)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("runs", nargs="+", help="run folders holding the CSV files")
    p.add_argument("--out", help="folder for the PNGs (default: RUNDIR/figures of the first run)")
    p.add_argument("--summary", help="summary.csv over epsilon for figures 10-11")
    p.add_argument("--strict", action="store_true", help="fail when an input is missing")
    a = p.parse_args(argv)
    out = a.out or os.path.join(a.runs[0], "figures")
    try:
        os.makedirs(out, exist_ok=True)
    except OSError as e:
        print(f"plot_figures.py: error: cannot create the figure folder {out} ({e.strerror or e})", file=sys.stderr)
        return 1
    written, skipped = [], []
    jobs = [
        (series_figure, (a.runs, out, written, "phi", "φ", "fig03_phi.png", "Fig. 3: packing fraction")),
        (series_figure, (a.runs, out, written, "z", "z", "fig04_z.png", "Fig. 4: mean coordination number")),
        (series_figure, (a.runs, out, written, "K_over_U", "K/U", "fig05_K_over_U.png",
                         "Fig. 5: kinetic / potential energy", True)),
        (rdf_figure, (a.runs, out, written)),
        (g6_figure, (a.runs, out, written)),
        (histogram_figure, (a.runs, out, written, "zeta_n.csv", "ζ$_n$ = |ΣF$_n$| / (m g)", "fig08_zeta_n.png",
                            "Fig. 8: normal-force ratio distribution")),
        (histogram_figure, (a.runs, out, written, "zeta_lj.csv", "ζ$_{LJ}$ = |ΣF$_{LJ}$| / (m g)",
                            "fig09_zeta_lj.png", "Fig. 9: long-range force ratio distribution")),
        (packing_figure, (a.runs[0], out, written)),
    ]
    if a.summary:
        jobs += [
            (epsilon_figure, (a.summary, out, written, "phi", "final φ", "fig10_phi_vs_epsilon.png",
                              "Fig. 10: packing fraction against ε")),
            (epsilon_figure, (a.summary, out, written, "z", "final z", "fig11_z_vs_epsilon.png",
                              "Fig. 11: coordination number against ε")),
        ]
    elif a.strict:
        skipped.append("figures 10-11: no --summary given")
    for fn, args in jobs:
        try:
            fn(*args)
        except MissingInput as e:
            skipped.append(str(e))
        except WriteFailed as e:
            print(f"plot_figures.py: error: {e}", file=sys.stderr)
            return 1
    for w in written:
        print("wrote", w)
    for s in skipped:
        print("skipped:", s, file=sys.stderr)
    if a.strict and skipped:
        return 1
    return 0 if written else 1


if __name__ == "__main__":
    sys.exit(main())
