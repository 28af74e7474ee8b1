#!/usr/bin/env python3
"""The scaling model of docs/mpi.md ("Scaling"): the distributed step's time per step on R ranks
for N triplets, from what bench_mpi and ping_pong measure on one machine.

    bench/mpi/scaling_model.py --compute-ns C --ghost-ns G --shell H --latency-us A \
        --bandwidth-gbs B [--imbalance I] [--ranks 8,64,...] [--triplets 1e6,1e7,1e8]

Inputs (each measured, see docs/mpi.md):
  C  compute CPU ns per owned triplet-step on one rank (bench_mpi, 1 rank)
  G  extra compute CPU ns per ghost per step (bench_mpi on 2 ranks: its compute less C times its
     owned bodies, over its ghosts)
  H  the ghost shell's depth in body spacings (bench_mpi on 2 ranks of a cube of N bodies cut by
     one plane: ghosts per rank over N^(2/3))
  A  one message's latency [us], B the bandwidth [GB/s] (ping_pong; between nodes, the network's)
  I  the largest rank's compute over the mean (bench_mpi's imbalance)

Model: a rank owns n = N / R bodies, a cube of n^(1/3) body spacings on a side; its ghosts are the
shell of depth H around it, (n^(1/3) + 2H)^3 - n; it exchanges with its 26 neighbours one message
each way per step (16 doubles per ghost). On 2 ranks the cut is one plane: H N^(2/3) ghosts, one
neighbour (the measured case the inputs come from) and takes part in one vote (an allreduce: 2 log2 R
latencies). Time per step = I (C n + G ghosts) + 26 A + bytes / B + 2 log2(R) A, against C N on
one rank. Prints the time per step, the ghost fraction and the parallel efficiency.
"""
import argparse
import math


def step_time(n_total, ranks, a):
    n = n_total / ranks
    if ranks == 1:
        return a.compute_ns * 1e-9 * n, 0.0
    if ranks == 2:  # one plane through a cube of N: one neighbour, one face of ghosts
        ghosts, neighbours = a.shell * n_total ** (2.0 / 3.0), 1
    else:
        side = n ** (1.0 / 3.0)
        ghosts, neighbours = (side + 2.0 * a.shell) ** 3 - n, 26
    compute = a.imbalance * (a.compute_ns * n + a.ghost_ns * ghosts) * 1e-9
    bytes_in = 16 * 8 * ghosts
    messages = neighbours * a.latency_us * 1e-6 + bytes_in / (a.bandwidth_gbs * 1e9)
    vote = 2.0 * math.log2(ranks) * a.latency_us * 1e-6
    return compute + messages + vote, ghosts / n


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--compute-ns", type=float, required=True)
    p.add_argument("--ghost-ns", type=float, required=True)
    p.add_argument("--shell", type=float, required=True)
    p.add_argument("--latency-us", type=float, required=True)
    p.add_argument("--bandwidth-gbs", type=float, required=True)
    p.add_argument("--imbalance", type=float, default=1.0)
    p.add_argument("--ranks", default="8,64,256,1024")
    p.add_argument("--triplets", default="1e6,1e7,1e8")
    a = p.parse_args()
    for name in ("compute_ns", "shell", "latency_us", "bandwidth_gbs", "imbalance"):
        if not getattr(a, name) > 0:
            p.error(f"--{name.replace('_', '-')} must be > 0")
    if a.ghost_ns < 0:
        p.error("--ghost-ns must be >= 0")
    ranks = [int(r) for r in a.ranks.split(",")]
    triplets = [float(t) for t in a.triplets.split(",")]
    print("| triplets | ranks | ms per step | ghosts per owned | efficiency |")
    print("| --- | --- | --- | --- | --- |")
    for n in triplets:
        t1, _ = step_time(n, 1, a)
        for r in ranks:
            t, g = step_time(n, r, a)
            print(f"| {n:.0e} | {r} | {t * 1e3:.3g} | {g:.3f} | {t1 / (r * t):.2f} |")


if __name__ == "__main__":
    main()
