#!/usr/bin/env python3
"""The projection in docs/scaling.md: a step's time on P ranks from the
measured one-thread step (fdem bench) and the seed mesh's partitions
(fdem partition), with the model written out there.

usage: python3 docs/scaling_projection.py
"""
import math

N = 203408            # seed mesh tets
W1_US = 21300.0       # one-thread step, initial insertion, us (docs/performance.md, 2026-12-22)
IMBALANCE = 1.05      # measured at 8-16 parts
RED_16 = 0.193        # redundancy - 1 at 16 parts (fdem partition)
GHOST_16 = 7140.0     # mean ghost nodes per rank at 16 parts
BYTES_PER_GHOST = 48
ALPHA_US = 2.0        # MPI message latency
BETA_B_PER_US = 10e3  # 10 GB/s
NBR_MAX = 26          # neighbours of a compact part in 3D

C = RED_16 / (16 / N) ** (1 / 3)


def step(P, n_per_rank):
    red = 1 + C * (1 / n_per_rank) ** (1 / 3)
    work = W1_US * IMBALANCE * red * n_per_rank / N
    ghosts = GHOST_16 * (n_per_rank / (N / 16)) ** (2 / 3)
    nbr = min(NBR_MAX, 11 + (NBR_MAX - 11) * math.log2(P / 16) / math.log2(1024 / 16)) if P > 16 else 11
    halo = nbr * ALPHA_US + ghosts * BYTES_PER_GHOST / BETA_B_PER_US
    reduce = 2 * 2 * ALPHA_US * math.log2(P)
    return red, work, ghosts, halo, reduce


print(f"c = {C:.2f}")
print("strong scaling, the seed mesh:")
print("| ranks | tets per rank | redundancy | work (us) | halo (us) | reductions (us) | step (us) | efficiency |")
print("|---|---|---|---|---|---|---|---|")
for P in (64, 128, 256, 512, 1024):
    n = N / P
    red, work, ghosts, halo, reduce = step(P, n)
    total = work + halo + reduce
    print(f"| {P:,} | {n:,.0f} | {red:.2f} | {work:.0f} | {halo:.0f} | {reduce:.0f} | {total:.0f} | {W1_US / (P * total):.0%} |")
print("weak scaling, 200,000 tets per rank (the halo hidden behind the interior's work):")
for P in (64, 1024):
    red, work, ghosts, halo, reduce = step(P, 200000)
    total = work + reduce
    print(f"P = {P}: redundancy {red:.3f}, work {work / 1000:.1f} ms, ghost nodes {ghosts:,.0f} "
          f"({ghosts * BYTES_PER_GHOST / 1e6:.1f} MB, {halo:.0f} us), reductions {reduce:.0f} us, "
          f"efficiency against one rank's own work {work / total:.1%}")
