#!/usr/bin/env python3
"""The model of docs/distributed.md ("A model of the scaling, on paper"): the efficiency of
N ranks, each running one of N chunks of the global batch, that all-gather every chunk's
gradient (4 bytes a parameter) in a ring, at 1, 10 and 25 Gbit/s. Not a measurement: the
inputs are, the compute per step T1 (one process, one thread) and the parameter count P
(`mograd bench ... --json`'s params), all-gathered in G gathers a step.

    E(N) = T1 / (N * (T1 / min(N, B) + (N - 1) * (4P / bandwidth + G * latency) + agreements))

B is the global batch (past B ranks, some ranks hold no rows); latency 50 us a message; the
two one-byte agreements of a step (stop signal) cost 2 * 2 * latency * ceil(log2 N)."""

LATENCY = 50e-6
# name: (parameters, seconds a step at 1 rank x 1 thread, global batch, gathers a step). The
# cleaner's and the GAN's T1 are an idle machine's: the mean of the two 1 x 1 rounds of
# bench/RESULTS.md's 2026-12-24 07:26 UTC measurement (measure_scaling.sh, idle 2-core AMD
# EPYC); a step measured under load is longer, which makes the exchange look smaller than it
# is. The regressor's step is one batch through each of its six stages (the regressor and the
# autoencoder of three face groups, each its own gather; P their sum, `mograd bench edit-infer
# --json`'s params), and no idle figure exists: T1 is the shortest 1 x 1 round of the loaded
# 2026-12-24 14:40 UTC measurement (MODEL=regressor measure_scaling.sh, load average 4.8-7.2),
# load only adding to a step. The GAN gathers twice, for its D and its G step.
MODELS = {"cleaner": (255266, 0.0935, 32, 1), "regressor": (963424, 0.280, 128, 6), "inpaint": (589955, 0.1665, 32, 2)}
GBITS = (1, 10, 25)
RANKS = (2, 4, 8, 16, 32, 64)


def efficiency(params, t1, batch, gathers, ranks, gbits):
    bandwidth = gbits * 1e9 / 8
    compute = t1 / min(ranks, batch)
    gather = (ranks - 1) * (4 * params / bandwidth + gathers * LATENCY)
    agreements = 2 * 2 * LATENCY * max(1, (ranks - 1).bit_length())
    return t1 / (ranks * (compute + gather + agreements))


for name, (params, t1, batch, gathers) in MODELS.items():
    print(f"\n**{name}**: {params} parameters ({4 * params / 1e6:.2f} MB a chunk), T1 {t1} s, batch {batch}\n")
    print("| ranks | " + " | ".join(f"{g} Gbit/s" for g in GBITS) + " |")
    print("| --- |" + " --- |" * len(GBITS))
    for n in RANKS:
        print(f"| {n} | " + " | ".join(f"{100 * efficiency(params, t1, batch, gathers, n, g):.0f} %" for g in GBITS) + " |")
