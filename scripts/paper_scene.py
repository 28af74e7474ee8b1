#!/usr/bin/python3
"""The paper-scene table and figure (docs/validation.md, "The paper's measurement, box and
statistics"): one row per triplet_packing run folder, every run measured again under each
definition by analyze_packing from its final_spheres.csv (so that runs written by builds before
the definitions existed are measured the same way), then φ and z against ε, the paper's values
beside each damping's mean ± standard error.

usage: scripts/paper_scene.py --analyze PATH [--csv FILE] [--png FILE] [--append] [--markdown] RUN_DIR...
  --analyze  the analyze_packing binary (build/release/examples/analyze_packing/analyze_packing)
  --csv      the table to write (default docs/paper-scene.csv); with --append, rows of folders
             already in it are replaced and the others kept
  --png      the figure, drawn from the whole table (default docs/paper-scene.png; "" for none)
  --markdown print the table as docs/validation.md shows it (else as CSV)
Each RUN_DIR is a finished run (config.toml, final.csv, final_spheres.csv, series.csv); the columns
are named in COLUMNS (lateral_gap: the smallest wall gap at the end; lateral_gap_max: the largest
mean of the four side-wall gaps over series.csv). Exit 1 if a folder is not a finished run or
analyze_packing fails.
"""
import argparse
import csv
import math
import os
import subprocess
import sys
import tempfile

COLUMNS = ["triplets", "epsilon_zJ", "damping", "seed", "phi", "phi_whole_bodies", "z", "z_offset_0.05",
           "z_ratio_1.15", "relaxation_time", "t_end", "lateral_gap", "lateral_gap_max", "cpu_seconds", "wall_seconds",
           "folder"]

# The paper's results (its Table: φ and z at ε = 0, 25, 50 in its unit; 15.5 and 31 zJ here,
# docs/validation.md "The unit of ε"), each value as printed with the digit in brackets, and the
# bracket read as an uncertainty of the last digit shown.
PAPER = [(0.0, 0.548, 0.08, 9.37, 0.7), (15.5, 0.477, 0.07, 9.87, 0.7), (31.0, 0.359, 0.09, 10.32, 0.2)]


def read_config(path):
    entries = {}
    with open(path) as f:
        for line in f:
            line = line.strip()
            if not line or line.startswith("#") or "=" not in line:
                continue
            key, value = (s.strip() for s in line.split("=", 1))
            entries[key] = value.strip('"')
    return entries


def read_row(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if len(rows) != 1:
        raise ValueError(f"{path}: expected one row, found {len(rows)}")
    return rows[0]


def damping_label(cfg):
    if "restitution" in cfg:
        label = f"e={float(cfg['restitution']):g}"
    else:
        label = f"gamma_n={float(cfg['gamma-n']):g}"
        if cfg.get("stiff-damping") == "true":
            label += ",printed" if cfg.get("unclamped") == "true" else ",clamped"
    if cfg.get("wall-cohesion") == "true":
        label += ",wall-cohesion"
    return label


def largest_series_gap(run):
    """The largest mean gap between the aggregate and the four side walls over series.csv [m]
    (NaN where series.csv has no gap columns: builds before them)."""
    walls = ("lateral_gap_x_lo", "lateral_gap_x_hi", "lateral_gap_y_lo", "lateral_gap_y_hi")
    with open(os.path.join(run, "series.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows or walls[0] not in rows[0]:
        return math.nan
    return max(sum(float(r[w]) for w in walls) / 4.0 for r in rows)


def measure(run, analyze):
    cfg = read_config(os.path.join(run, "config.toml"))
    own = read_row(os.path.join(run, "final.csv"))
    with tempfile.TemporaryDirectory() as out:
        p = subprocess.run([analyze, "--final-csv", run, "--out", out], stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, text=True)
        if p.returncode != 0:
            raise RuntimeError(f"analyze_packing on {run} exited {p.returncode}: {p.stderr.strip()}")
        a = read_row(os.path.join(out, "final.csv"))
    cells = [int(c) for c in cfg["cells"].strip("[]").split(",")]
    # analyze_packing's exact phi must be the run's own (the same definition, the same packing).
    if abs(float(a["phi"]) - float(own["phi"])) > 1e-9 and not math.isnan(float(own["phi"])):
        raise RuntimeError(f"{run}: analyze_packing's phi {a['phi']} differs from the run's {own['phi']}")
    return {
        "triplets": cells[0] * cells[1] * cells[2],
        "epsilon_zJ": float(cfg["epsilon"]),
        "damping": damping_label(cfg),
        "seed": int(cfg["seed"]),
        "phi": float(a["phi"]),
        "phi_whole_bodies": float(a["phi_whole_bodies"]),
        "z": float(a["z"]),
        "z_offset_0.05": float(a["z_offset_0.05"]),
        "z_ratio_1.15": float(a["z_ratio_1.15"]),
        "relaxation_time": float(own["relaxation_time"]),
        "t_end": float(own["t_end"]),
        "lateral_gap": float(a["lateral_gap"]),
        "lateral_gap_max": largest_series_gap(run),
        "cpu_seconds": float(own.get("cpu_seconds", "nan")),
        "wall_seconds": float(own["wall_seconds"]),
        "folder": os.path.basename(os.path.normpath(run)),
    }


def mean_err(values):
    v = [x for x in values if not math.isnan(x)]
    if not v:
        return math.nan, math.nan
    m = sum(v) / len(v)
    if len(v) < 2:
        return m, math.nan
    return m, math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1) / len(v))


def plot(rows, png):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    eps = [p[0] for p in PAPER]
    axes[0].errorbar(eps, [p[1] for p in PAPER], yerr=[p[2] for p in PAPER], fmt="ks", capsize=4, label="paper")
    axes[1].errorbar(eps, [p[3] for p in PAPER], yerr=[p[4] for p in PAPER], fmt="ks", capsize=4, label="paper")
    groups = sorted({(r["triplets"], r["damping"]) for r in rows})
    markers = "o^vD<>p*"
    for g, (n, damping) in enumerate(groups):
        sub = [r for r in rows if (r["triplets"], r["damping"]) == (n, damping)]
        xs = sorted({r["epsilon_zJ"] for r in sub})
        shift = 0.4 * (g - (len(groups) - 1) / 2)
        for ax, cols in ((axes[0], [("phi", "exact"), ("phi_whole_bodies", "whole bodies")]),
                         (axes[1], [("z", "offset 0.15"), ("z_offset_0.05", "offset 0.05"), ("z_ratio_1.15", "ratio 1.15")])):
            for c, (col, what) in enumerate(cols):
                stats = [mean_err([r[col] for r in sub if r["epsilon_zJ"] == x]) for x in xs]
                counts = [sum(1 for r in sub if r["epsilon_zJ"] == x) for x in xs]
                ax.errorbar([x + shift + 0.15 * c for x in xs], [s[0] for s in stats],
                            yerr=[0.0 if math.isnan(s[1]) else s[1] for s in stats], fmt=markers[g % len(markers)],
                            mfc="none" if c else None, capsize=2,
                            label=f"{n} triplets, {damping}, {what} (n = {'/'.join(map(str, counts))})")
    axes[0].set_ylabel("final φ")
    axes[1].set_ylabel("final z")
    for ax in axes:
        ax.set_xlabel("ε [zJ]")
        ax.legend(fontsize=6)
        ax.grid(alpha=0.3)
    fig.suptitle("The paper's φ and z against grains' runs under each definition (mean ± standard error)", fontsize=9)
    fig.tight_layout()
    tmp = png + ".tmp.png"
    fig.savefig(tmp, dpi=120)
    os.replace(tmp, png)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--analyze", required=True)
    p.add_argument("--csv", default="docs/paper-scene.csv")
    p.add_argument("--png", default="docs/paper-scene.png")
    p.add_argument("--append", action="store_true")
    p.add_argument("--markdown", action="store_true")
    p.add_argument("runs", nargs="*")
    a = p.parse_args()
    rows = []
    if a.append and os.path.exists(a.csv):
        with open(a.csv, newline="") as f:
            for r in csv.DictReader(f):
                rows.append({k: (r[k] if k in ("damping", "folder") else
                                 int(r[k]) if k in ("triplets", "seed") else float(r[k])) for k in COLUMNS})
    for run in a.runs:
        try:
            row = measure(run, a.analyze)
        except (OSError, KeyError, ValueError, RuntimeError) as e:
            print(f"paper_scene.py: error: {run}: {e}", file=sys.stderr)
            return 1
        rows = [r for r in rows if r["folder"] != row["folder"]] + [row]
    rows.sort(key=lambda r: (r["triplets"], r["damping"], r["epsilon_zJ"], r["seed"]))
    tmp = a.csv + ".tmp"
    with open(tmp, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(COLUMNS)
        for r in rows:
            w.writerow([repr(r[c]) if isinstance(r[c], float) else r[c] for c in COLUMNS])
    os.replace(tmp, a.csv)
    if a.png:
        plot(rows, a.png)
    if a.markdown:
        shown = [c for c in COLUMNS if c != "folder"]
        print("| " + " | ".join(shown) + " |")
        print("|" + " --- |" * len(shown))
        fmt = {"phi": "{:.3f}", "phi_whole_bodies": "{:.3f}", "z": "{:.2f}", "z_offset_0.05": "{:.2f}",
               "z_ratio_1.15": "{:.2f}", "relaxation_time": "{:.3g}", "t_end": "{:.3g}", "lateral_gap": "{:.2g}",
               "lateral_gap_max": "{:.2g}",
               "cpu_seconds": "{:.0f}", "wall_seconds": "{:.0f}", "epsilon_zJ": "{:g}"}
        for r in rows:
            print("| " + " | ".join(fmt.get(c, "{}").format(r[c]) if not (isinstance(r[c], float) and math.isnan(r[c]))
                                    else "–" for c in shown) + " |")
    else:
        for r in rows:
            print(",".join(f"{r[c]:.4g}" if isinstance(r[c], float) else str(r[c]) for c in COLUMNS))
    return 0


if __name__ == "__main__":
    sys.exit(main())
