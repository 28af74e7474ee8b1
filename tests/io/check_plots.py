"""Runs examples/triplet_packing/plot_figures.py on the synthetic outputs of sample_outputs and
checks that every figure is a readable PNG of sensible size. Exit 77 (CTest: skipped) when
matplotlib or numpy is missing.
usage: check_plots.py PLOT_SCRIPT RUNDIR"""
import os
import subprocess
import sys

try:
    import matplotlib  # noqa: F401
    import matplotlib.image
    import numpy  # noqa: F401
except ImportError as e:
    print(f"check_plots: skipped, {e}")
    sys.exit(77)

EXPECTED = ["fig03_phi.png", "fig04_z.png", "fig05_K_over_U.png", "fig06_rdf.png", "fig07_g6.png",
            "fig08_zeta_n.png", "fig09_zeta_lj.png", "fig10_phi_vs_epsilon.png", "fig11_z_vs_epsilon.png",
            "final_packing.png"]

# Runs plot_figures.main with every PNG write failing as on a full disk (ENOSPC after a partial
# write).
FULL_DISK = """
import errno, importlib.util, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.figure
def full(self, fname, *a, **k):
    open(fname, "wb").write(b"\\x89PNG")
    raise OSError(errno.ENOSPC, "No space left on device")
matplotlib.figure.Figure.savefig = full
script, out, run = sys.argv[1:4]
spec = importlib.util.spec_from_file_location("plot_figures", script)
m = importlib.util.module_from_spec(spec)
spec.loader.exec_module(m)
sys.exit(m.main(["--out", out, run]))
"""


def main():
    script, run = sys.argv[1], sys.argv[2]
    out = os.path.join(run, "figures")
    if os.path.isdir(out):
        for f in os.listdir(out):
            os.remove(os.path.join(out, f))
    res = subprocess.run([sys.executable, script, "--strict", "--summary", os.path.join(run, "summary.csv"),
                          "--out", out, run], capture_output=True, text=True)
    print(res.stdout)
    print(res.stderr, file=sys.stderr)
    failures = []
    if res.returncode != 0:
        failures.append(f"plot_figures.py exited {res.returncode}")
    for name in EXPECTED:
        path = os.path.join(out, name)
        if not os.path.isfile(path):
            failures.append(f"{name} missing")
            continue
        with open(path, "rb") as f:
            if f.read(8) != b"\x89PNG\r\n\x1a\n":
                failures.append(f"{name} is not a PNG")
                continue
        img = matplotlib.image.imread(path)
        if img.ndim != 3 or img.shape[0] < 200 or img.shape[1] < 200:
            failures.append(f"{name}: image shape {img.shape}")
        elif float(img[..., :3].std()) == 0.0:
            failures.append(f"{name}: blank image")
    # A missing input must fail --strict, naming the file.
    missing = subprocess.run([sys.executable, script, "--strict", "--out", out, os.path.join(run, "nonexistent")],
                             capture_output=True, text=True)
    if missing.returncode == 0 or "series.csv not found" not in missing.stderr:
        failures.append("a missing series.csv did not fail --strict with its name")
    # A PNG that cannot be written (a full disk) is an error naming the file, exit 1, and leaves
    # no temporary file behind.
    full = subprocess.run([sys.executable, "-c", FULL_DISK, script, out, run], capture_output=True, text=True)
    if full.returncode != 1 or "error: writing" not in full.stderr or "No space left on device" not in full.stderr:
        failures.append(f"a full disk did not fail with the file named (exit {full.returncode}: {full.stderr.strip()})")
    if any(f.endswith(".tmp") for f in os.listdir(out)):
        failures.append("a failed write left a .tmp file")
    if failures:
        print("\n".join("FAIL: " + f for f in failures))
        return 1
    print("check_plots: all figures written")
    return 0


if __name__ == "__main__":
    sys.exit(main())
