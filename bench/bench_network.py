"""Network compilation and evaluation: ours (reference and batched) against neat-python.

Genomes shaped as a few generations of NEAT shape them (test/genomes.py evolved_genome: 17
inputs, 6 outputs, 4 hidden nodes, 63 enabled connections), clamped (the paper's
activation) and sigmoid (neat-python's default, a transcendental: evaluated per element
with `math` for bit-exactness). Targets: compile under 100 us per genome; batched
evaluation under 3 us per network per step at K = 64 and 256.

    python bench/bench_network.py [--write]
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "test"), str(ROOT / "bench")]
import neat  # noqa: E402

from bench_results import update_section  # noqa: E402
from genomes import evolved_genome  # noqa: E402
from machine import describe  # noqa: E402
from neat_python_baseline import config as neat_config, to_neat  # noqa: E402

from eneat_ros.neat.batched import BatchedNetworks  # noqa: E402
from eneat_ros.neat.network import FeedForwardNetwork, compile_genome  # noqa: E402


def best_of(repeats: int, fn) -> float:
    """Least wall time of `repeats` runs: the machine is shared, noise only adds."""
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def measure(activation: str, steps: int = 50, repeats: int = 5) -> list[tuple[str, str]]:
    rng = np.random.default_rng(0)
    genomes = [evolved_genome(rng, k, activation=activation) for k in range(512)]
    cfg = neat_config()
    cfg.genome_config.activation_options = [activation]
    neat_genomes = [to_neat(g) for g in genomes]
    n = len(genomes)
    rows = []
    us = lambda seconds, count: f"{seconds / count * 1e6:.1f}"

    t_compile = best_of(repeats, lambda: [compile_genome(g, 17, 6) for g in genomes])
    rows.append(("compile_genome (validate, prune, order, pack)", us(t_compile, n)))
    nets = [compile_genome(g) for g in genomes]
    batch = BatchedNetworks(256, 17, 6)
    for k, net in enumerate(nets):  # the rows grow to fit, as in a rollout's first loads
        batch.set(k % 256, net)
    t_set = best_of(repeats, lambda: [batch.set(k % 256, nets[k]) for k in range(n)])
    rows.append(("BatchedNetworks.set (load a network into a slot)", us(t_set, n)))
    rows.append(("refill: compile + set", us(t_compile + t_set, n)))
    t = best_of(repeats, lambda: [FeedForwardNetwork.create(g) for g in genomes])
    rows.append(("FeedForwardNetwork.create (ours, reference)", us(t, n)))
    t = best_of(repeats, lambda: [neat.nn.FeedForwardNetwork.create(g, cfg)
                                  for g in neat_genomes])
    rows.append(("neat-python FeedForwardNetwork.create", us(t, n)))

    obs = rng.normal(size=(steps, 256, 17))
    lists = obs.tolist()
    refs = [FeedForwardNetwork(net) for net in nets[:256]]
    neat_nets = [neat.nn.FeedForwardNetwork.create(g, cfg) for g in neat_genomes[:256]]
    per_step = lambda seconds, k: f"{seconds / (steps * k) * 1e6:.2f}"
    t = best_of(repeats, lambda: [r.activate(x) for xs in lists for r, x in zip(refs, xs)])
    rows.append(("FeedForwardNetwork.activate (ours, reference), list", per_step(t, 256)))
    t = best_of(repeats, lambda: [r.activate(x) for xs in lists for r, x in zip(neat_nets, xs)])
    rows.append(("neat-python activate, list", per_step(t, 256)))
    t = best_of(repeats, lambda: [r.activate(x) for xs in obs for r, x in zip(neat_nets, xs)])
    rows.append(("neat-python activate, numpy row", per_step(t, 256)))
    for k in (64, 256):
        batch = BatchedNetworks(k, 17, 6)
        for slot in range(k):
            batch.set(slot, nets[slot])
        out = batch.activate(obs[0, :k])
        want = np.array([refs[slot].activate(lists[0][slot]) for slot in range(k)])
        assert out.tobytes() == want.tobytes(), "batched differs from the reference"
        t = best_of(repeats, lambda: [batch.activate(x[:k]) for x in obs])
        rows.append((f"BatchedNetworks.activate, K = {k}", per_step(t, k)))
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--write", action="store_true", help="update bench/RESULTS.md")
    args = parser.parse_args()
    results = {act: dict(measure(act)) for act in ("clamped", "sigmoid")}
    names = list(results["clamped"])
    units = ["us/genome"] * 5 + ["us/network/step"] * (len(names) - 5)
    lines = ["| | unit | clamped | sigmoid |", "|---|---|---|---|"]
    lines += [f"| {name} | {unit} | {results['clamped'][name]} | {results['sigmoid'][name]} |"
              for name, unit in zip(names, units)]
    table = "\n".join(lines)
    print(table)
    if args.write:
        update_section("Networks", "## Networks\n\n"
                       f"`python bench/bench_network.py --write`, {describe()}\n\n"
                       "Genomes as a few NEAT generations make them: 17 inputs, 6 outputs, "
                       "4 hidden nodes, 63 enabled connections (test/genomes.py "
                       "`evolved_genome`); 512 genomes, 50 steps of random observations, "
                       "best of 5. Batched output checked bit-identical to the reference.\n\n"
                       + table)


if __name__ == "__main__":
    main()
