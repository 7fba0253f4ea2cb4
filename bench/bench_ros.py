"""The ROS service against local training, on the same config, seed and generations.

Measured in one run, side by side, --repeats times alternately (one run of each moves by
10 to 20 % on a shared machine): evaluations per second of `eneat train` (one process,
all cores) and of `eneat launch` (evolver + simulators over real DDS, all cores); the bytes
and time per genome spent in messages (conversion + CDR serialisation of the request, and of
the result); and the evolver's idle time between a generation's last result and the next
generation's first request (breeding + message conversion, measured in-process).

    python bench/bench_ros.py [--generations 6] [--simulators 2] [--threads 1] [--repeats 3]
                              [--write]
"""
from __future__ import annotations

import argparse
import json
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from eneat_ros import messages  # noqa: E402
from eneat_ros.neat.evaluation import Evaluation  # noqa: E402
from eneat_ros.neat.evolution import Evolution  # noqa: E402
from eneat_ros.run_config import RunConfig  # noqa: E402

CONFIG = ROOT / "config" / "nc_eneat.yaml"


def evaluations_per_second(run_dir: Path, after: int = 0) -> float:
    """Evaluations per second from the end of generation `after` to the end of the run
    (generation 0 includes start-up and, for ROS, discovery)."""
    lines = [json.loads(t) for t in (run_dir / "stats.jsonl").read_text().splitlines()]
    elapsed = lines[-1]["elapsed_s"] - lines[after]["elapsed_s"]
    return (lines[-1]["evaluations"] - lines[after]["evaluations"]) / elapsed


def run(cmd: list[str]) -> None:
    subprocess.run(cmd, cwd=ROOT, check=True, stdout=subprocess.DEVNULL)


def message_costs(config: RunConfig) -> dict:
    from rclpy.serialization import serialize_message
    evo = Evolution(config.neat, 0)
    genomes = evo.ask()
    serialize_message(messages.genome_to_msg(genomes[0]))   # warm up: type support loads
    t0 = time.perf_counter()
    msgs = [messages.genome_to_msg(g) for g in genomes]
    sizes = [len(serialize_message(m)) for m in msgs]
    t1 = time.perf_counter()
    back = [messages.genome_from_msg(m) for m in msgs]
    t2 = time.perf_counter()
    evals = [Evaluation(g.key, 1.0, (1.0, 2.0), {"gym_return": 1.0, "distance": 1.0, "steps": 10})
             for g in back]
    result = messages.result_to_msg("r", 1, "s", evals, messages.EvaluationResult().header.stamp)
    t3 = time.perf_counter()
    rsize = len(serialize_message(result))
    [messages.evaluation_from_msg(e) for e in result.evaluations]
    t4 = time.perf_counter()
    # Idle time: what the evolver does between the last result and the next requests.
    evo.tell(evals)
    t5 = time.perf_counter()
    [messages.genome_to_msg(g) for g in evo.ask()]
    t6 = time.perf_counter()
    n = len(genomes)
    return {"genome_bytes": statistics.fmean(sizes), "result_bytes": rsize / n,
            "encode_us": 1e6 * (t1 - t0) / n, "decode_us": 1e6 * (t2 - t1) / n,
            "result_us": 1e6 * ((t3 - t2) + (t4 - t3)) / n,
            "idle_ms": 1e3 * (t6 - t4 - 0), "breed_ms": 1e3 * (t5 - t4),
            "connections": statistics.fmean(len(g.connections) for g in genomes)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--generations", type=int, default=6)
    ap.add_argument("--simulators", type=int, default=2)
    ap.add_argument("--threads", type=int, default=1, help="physics threads per simulator")
    ap.add_argument("--max-steps", type=int, default=1000)
    ap.add_argument("--settle", type=int, default=3,
                    help="generations after which the steady-state ratio is measured")
    ap.add_argument("--repeats", type=int, default=3,
                    help="runs of each, alternating; the table gives medians and each run")
    ap.add_argument("--write", action="store_true")
    args = ap.parse_args()
    common = ["--config", str(CONFIG), "--generations", str(args.generations), "--quiet"]
    with tempfile.TemporaryDirectory() as tmp:
        cfg = Path(tmp) / "bench.yaml"
        cfg.write_text(CONFIG.read_text().replace("max_steps: 5000",
                                                  f"max_steps: {args.max_steps}"))
        common[1] = str(cfg)
        local, ros, steady = [], [], []
        for repeat in range(args.repeats):      # alternating, so that load drifts hit both
            train_dir, ros_dir = Path(tmp) / f"train{repeat}", Path(tmp) / f"ros{repeat}"
            run([sys.executable, "-m", "eneat_ros.cli", "train", *common,
                 "--run-dir", str(train_dir)])
            run([sys.executable, "-m", "eneat_ros.cli", "launch", *common,
                 "--run-dir", str(ros_dir), "--simulators", str(args.simulators),
                 "--threads", str(args.threads)])
            assert (train_dir / "stats.jsonl").read_text().count("\n") == \
                (ros_dir / "stats.jsonl").read_text().count("\n") == args.generations
            local.append(evaluations_per_second(train_dir))
            ros.append(evaluations_per_second(ros_dir))
            # Until every simulator's heartbeat has reached the evolver, work goes to those
            # it knows: the first generations after start-up may run on fewer simulators.
            steady.append(evaluations_per_second(ros_dir, args.settle) /
                          evaluations_per_second(train_dir, args.settle))
        costs = message_costs(RunConfig.from_file(cfg))
    ratios = [r / l for r, l in zip(ros, local)]

    def spread(values, fmt):
        return (f"{fmt(statistics.median(values))} (runs: "
                f"{', '.join(fmt(v) for v in values)})")
    percent, rate = "{:.0%}".format, "{:.0f}".format
    table = "\n".join([
        "| measure | value: median of the runs (each run) |", "|---|---|",
        f"| `eneat train` evaluations/s | {spread(local, rate)} |",
        f"| `eneat launch` ({args.simulators} simulator(s) × {args.threads} thread(s)) "
        f"evaluations/s | {spread(ros, rate)} |",
        f"| ROS / local | **{spread(ratios, percent)}** (target ≥ 90%) |",
        f"| ROS / local after generation {args.settle} | {spread(steady, percent)} |",
        f"| Genome message, CDR bytes (initial genome, {costs['connections']:.0f} connections) | "
        f"{costs['genome_bytes']:.0f} |",
        f"| Result bytes per genome | {costs['result_bytes']:.0f} |",
        f"| Genome → message + serialise, µs/genome | {costs['encode_us']:.0f} |",
        f"| Message → validated genome, µs/genome | {costs['decode_us']:.0f} |",
        f"| Result encode + decode, µs/genome | {costs['result_us']:.0f} |",
        f"| Evolver idle between generations (breed + convert 200), ms | {costs['idle_ms']:.1f} |",
    ])
    print(table)
    if args.write:
        sys.path.insert(0, str(ROOT / "bench"))
        from bench_results import update_section
        update_section("ROS service vs local training", (
            f"## ROS service vs local training\n\n`python bench/bench_ros.py --generations "
            f"{args.generations} --simulators {args.simulators} --threads {args.threads} "
            f"--max-steps {args.max_steps} --repeats {args.repeats} --write`, "
            f"{time.strftime('%Y-%m-%d')}, {platform.machine()}, 2 cores shared with other "
            f"work. NC-eNEAT, population 200, episodes of at most {args.max_steps} steps; "
            f"rates exclude generation 0 (start-up and discovery), the second ratio "
            f"generations 0 to {args.settle}.\n\n{table}\n"))


if __name__ == "__main__":
    main()
