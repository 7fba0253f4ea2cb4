"""Rollout throughput: the batched evaluator against the physics ceiling and neat-python.

Genomes drawn like an initial population (17 inputs, 6 outputs, half the input->output
connections, clamped, weights N(0, 1)), two episode settings: terminating on a fall (early
evolution: these episodes last 17 steps on average, slots are refilled all the time) and
not terminating (1000 steps each). Measured, in one run, each in its own process (so that
its peak RSS is its own), best of --repeats:

- ours: BatchEvaluator(slots=K, threads=all cores).evaluate(jobs), K = 64 and 256;
- ceiling: the same MuJoCo steps by mujoco.batch.Batch alone, same threads, no networks:
  the same initial states, episode lengths and resets, and the very controls the networks
  gave (recorded beforehand with the reference network in a plain mj_step loop, replayed
  with one array write per step), so that the physics is step for step ours (target: ours
  >= 95 % of it). Three times: one Batch with all the threads and two Batches in ours'
  arrangement (half the slots and threads each, each looping on its own thread), both in
  ours' lean physics configuration (eneat_ros.sim.physics), the strict measure of what
  ours adds to the physics; and one Batch stepping gymnasium's configuration, the
  Walker2d-v5 model as a user steps it;
- neat-python 2.x ParallelEvaluator (all cores) with its FeedForwardNetwork and
  gymnasium.make('Walker2d-v5'), written as its users write it, on the same genomes and
  episode seeds (target: ours >= 1.5x); its returns are checked equal to ours.

    python bench/bench_rollout.py [--repeats 2] [--write]
"""
from __future__ import annotations

import argparse
import json
import math
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "test"), str(ROOT / "bench")]

RUN_SEED = 1
SETTINGS = {   # name: (episode keys, number of genomes)
    "terminating": ({}, 3072),     # ~53k steps: long enough to average out a busy moment
    "non-terminating, 1000 steps": ({"terminate_when_unhealthy": False, "max_steps": 1000},
                                    96),
}


PHYSICS_STEPS = 20_000
SPLIT_GENOMES = {"terminating": 1024, "non-terminating, 1000 steps": 24}
PHYSICS_NOTE = ("The physics ours runs (`eneat_ros.sim.physics`): gymnasium's model and "
                "MuJoCo with the stage timers silenced and island discovery off, which "
                "changes no bit of any trajectory (test/test_physics.py). CPU per control "
                "step of a plain `mj_step` loop on one thread, replaying the recorded "
                "episodes (20k steps), best of the repeats. The lean ceilings above run this "
                "same physics; neat-python runs gymnasium's.")
SPLIT_NOTE = ("Where the CPU goes, per control step of one simulation, on one thread "
              "(`time.thread_time` inside and outside the physics call, best of the "
              "repeats): ours with one lane (physics on the main thread, inside "
              "`Batch.step`), neat-python's eval_genome run serially (inside gymnasium's "
              "`mujoco.mj_step`; the rest is its network, gymnasium's Python and "
              "mj_rnePostConstraint). CPU time depends less on the other load than wall "
              "time does (a busy host still slows it): physics / (physics + Python) bounds "
              "ours / ceiling when the Python cannot hide behind physics, and neat-python's "
              "CPU per step over ours is ours / neat-python when both use the cores equally "
              "well.")


def jobs_for(setting: str):
    from eneat_ros.sim.config import EpisodeConfig
    from eneat_ros.sim.seeds import episode_seed
    from genomes import initial_genome
    keys, n = SETTINGS[setting]
    rng = np.random.default_rng(0)
    genomes = [initial_genome(rng, k) for k in range(n)]
    return EpisodeConfig(**keys), [(g, episode_seed(RUN_SEED, g.key)) for g in genomes]


def peak_rss_mb(who=resource.RUSAGE_SELF) -> float:
    return resource.getrusage(who).ru_maxrss / 1024


# ------------------------------------------------------------------------ children
def run_ours(setting: str, slots: int) -> dict:
    from eneat_ros.sim.batch import BatchEvaluator
    episode, jobs = jobs_for(setting)
    with BatchEvaluator(episode, slots=slots) as evaluator:
        evaluator.evaluate(jobs[:4])   # warm up: load the compiled kernels (numba's cache)
        t = time.perf_counter()
        results = evaluator.evaluate(jobs)
        seconds = time.perf_counter() - t
    lengths = [r.metrics["steps"] for r in results]
    return {"seconds": seconds, "steps": sum(lengths), "rss_mb": peak_rss_mb(),
            "lengths": lengths, "returns": [r.metrics["gym_return"] for r in results]}


def record_controls(setting: str, path: Path) -> None:
    """Every job's controls, step by step, from a plain mj_step loop with the reference
    network (the same bits the batched evaluator computes), for the ceiling to replay."""
    import mujoco

    from eneat_ros.neat.network import FeedForwardNetwork
    from eneat_ros.sim.rewards import GymReward
    from eneat_ros.sim.rollout import make_env
    from eneat_ros.sim.seeds import initial_state
    episode, jobs = jobs_for(setting)
    env = make_env(episode)
    sim = env.unwrapped
    model, data = sim.model, mujoco.MjData(sim.model)
    health = GymReward(sim.dt, (episode.healthy_z_min, episode.healthy_z_max),
                       (episode.healthy_angle_min, episode.healthy_angle_max))
    controls = []
    for genome, seed in jobs:
        net = FeedForwardNetwork.create(genome)
        mujoco.mj_resetData(model, data)
        data.qpos[:], data.qvel[:] = initial_state(seed, sim.init_qpos, sim.init_qvel,
                                                   episode.reset_noise_scale)
        steps = []
        while len(steps) < episode.max_steps:
            obs = np.concatenate((data.qpos[1:], np.clip(data.qvel, -10.0, 10.0)))
            data.ctrl[:] = net.activate(obs.tolist())
            steps.append(data.ctrl.copy())
            mujoco.mj_step(model, data, nstep=episode.frame_skip)
            if episode.terminate_when_unhealthy and not health.healthy(data.qpos[None])[0]:
                break
        controls.append(np.array(steps))
    np.savez(path, lengths=[len(c) for c in controls], controls=np.concatenate(controls))


def run_ceiling(setting: str, slots: int, path: str, lanes: int, lean: bool) -> dict:
    """Batch alone doing exactly ours' MuJoCo steps: the same initial states, the same
    controls (replayed), the same episode lengths and resets (as ours resets: no forward);
    no networks, no rewards, one fancy-indexed control write per step. lanes = 1: one
    Batch with all the threads; lanes = 2: ours' arrangement, two Batches of half the
    slots with half the threads, each looping on its own thread. lean: ours' physics
    configuration, else gymnasium's (the Walker2d-v5 model as a user steps it)."""
    import threading

    import mujoco
    from mujoco import batch as mjbatch

    from eneat_ros.sim.physics import lean_physics
    from eneat_ros.sim.rollout import make_env
    from eneat_ros.sim.seeds import initial_state
    episode, jobs = jobs_for(setting)
    recorded = np.load(path)
    lengths, controls = recorded["lengths"], recorded["controls"]
    first = np.cumsum(lengths) - lengths
    env = make_env(episode)
    sim = env.unwrapped
    starts = [initial_state(seed, sim.init_qpos, sim.init_qvel, episode.reset_noise_scale)
              for _, seed in jobs]
    model = lean_physics(sim.model) if lean else sim.model
    queue, lock = iter(range(len(jobs))), threading.Lock()
    taken = [0]

    class Lane:
        """One Batch replaying its slots' controls, refilled as ours refills (at most its
        share of the jobs left)."""

        def __init__(self, n: int, threads: int):
            self.b = mjbatch.Batch(model, n, nthread=threads)
            self.qpos, self.qvel = self.b.bind("qpos"), self.b.bind("qvel")
            self.ctrl = self.b.bind("ctrl")
            self.left = np.zeros(n, np.int64)
            self.at = np.zeros(n, np.int64)    # row of `controls` each slot plays next
            self.share = n / slots

        def refill(self, free, limit=None):
            chosen = []
            with lock:
                if limit is None:
                    limit = math.ceil((len(jobs) - taken[0]) * self.share)
                for slot in free[:limit]:
                    i = next(queue, None)
                    if i is None:
                        break
                    taken[0] += 1
                    self.left[slot], self.at[slot] = lengths[i], first[i]
                    chosen.append((slot, i))
            if chosen:
                self.b.reset([s for s, _ in chosen], stage=mujoco.mjtStage.mjSTAGE_NONE)
                for slot, i in chosen:
                    self.qpos[slot], self.qvel[slot] = starts[i]
            busy = self.left > 0
            self.ids = None if busy.all() else np.flatnonzero(busy)

        def run(self):
            while (self.left > 0).any():
                self.ctrl[:] = controls[np.minimum(self.at, len(controls) - 1)]
                self.b.step(self.ids, nstep=episode.frame_skip)
                busy = self.left > 0
                self.left[busy] -= 1
                self.at += 1
                ended = np.flatnonzero(busy & (self.left == 0))
                if len(ended):
                    self.refill(ended.tolist())

    cores = os.cpu_count()
    if lanes == 1:
        parts = [Lane(slots, cores)]
    else:
        parts = [Lane(slots - slots // 2, cores - cores // 2), Lane(slots // 2, cores // 2)]
    t = time.perf_counter()
    for lane in parts:
        lane.refill(list(range(len(lane.left))), math.ceil(len(jobs) * lane.share))
    runs = [threading.Thread(target=lane.run) for lane in parts]
    for run in runs:
        run.start()
    for run in runs:
        run.join()
    seconds = time.perf_counter() - t
    return {"seconds": seconds, "steps": int(lengths.sum()), "rss_mb": peak_rss_mb()}


def run_physics(setting: str, path: str, lean: bool) -> dict:
    """CPU per control step of a plain mj_step loop replaying the recorded episodes (the
    first PHYSICS_STEPS steps' worth), on one thread: gymnasium's configuration, or the
    lean one ours runs (eneat_ros.sim.physics: timers silenced, island discovery off)."""
    import mujoco

    from eneat_ros.sim.physics import lean_physics
    from eneat_ros.sim.rollout import make_env
    from eneat_ros.sim.seeds import initial_state
    episode, jobs = jobs_for(setting)
    recorded = np.load(path)
    lengths, controls = recorded["lengths"], recorded["controls"]
    lengths = lengths[:np.searchsorted(np.cumsum(lengths), PHYSICS_STEPS) + 1]
    sim = make_env(episode).unwrapped
    model = lean_physics(sim.model) if lean else sim.model
    data = mujoco.MjData(model)
    t, row = time.thread_time(), 0
    for (_, seed), length in zip(jobs, lengths):
        mujoco.mj_resetData(model, data)
        data.qpos[:], data.qvel[:] = initial_state(seed, sim.init_qpos, sim.init_qvel,
                                                   episode.reset_noise_scale)
        for step in range(length):
            data.ctrl[:] = controls[row + step]
            mujoco.mj_step(model, data, nstep=episode.frame_skip)
        row += length
    return {"us": (time.thread_time() - t) / lengths.sum() * 1e6}


def run_neat_python(setting: str) -> dict:
    import neat

    from neat_python_baseline import config, eval_genome, init_worker, to_neat
    episode, jobs = jobs_for(setting)
    cfg = config()
    genomes = [(g.key, to_neat(g)) for g, _ in jobs]
    workers = os.cpu_count()
    with neat.ParallelEvaluator(workers, eval_genome, initializer=init_worker,
                                initargs=(episode, RUN_SEED)) as evaluator:
        evaluator.evaluate(genomes[:4 * workers], cfg)     # warm up: one env per worker
        t = time.perf_counter()
        evaluator.evaluate(genomes, cfg)
        seconds = time.perf_counter() - t
    return {"seconds": seconds, "rss_mb": peak_rss_mb(),
            "worker_rss_mb": peak_rss_mb(resource.RUSAGE_CHILDREN),
            "returns": [g.fitness for _, g in genomes]}


def run_split(setting: str, slots: int) -> dict:
    """Where the main thread's CPU goes, load-independently: one lane (physics on the
    main thread), CPU time inside Batch.step against everything else."""
    from eneat_ros.sim import batch
    episode, jobs = jobs_for(setting)
    inside = [0.0]
    step = batch._Lane.physics

    def timed(lane):
        t = time.thread_time()
        step(lane)
        inside[0] += time.thread_time() - t

    batch._Lane.physics = timed
    with batch.BatchEvaluator(episode, slots=slots, threads=1) as evaluator:
        evaluator.evaluate(jobs[:slots])
        inside[0] = 0.0
        t = time.thread_time()
        results = evaluator.evaluate(jobs)
        total = time.thread_time() - t
    steps = sum(r.metrics["steps"] for r in results)
    return {"physics_us": inside[0] / steps * 1e6, "python_us": (total - inside[0]) / steps * 1e6,
            "cpu_us": total / steps * 1e6}


def run_neat_split(setting: str) -> dict:
    """neat-python's CPU per control step, load-independently: its eval_genome run serially
    in this process, CPU time inside mujoco.mj_step (gymnasium's physics call, one per
    step) against everything else (networks, gymnasium's Python, rnePostConstraint)."""
    import mujoco

    from neat_python_baseline import config, eval_genome, init_worker, to_neat
    episode, jobs = jobs_for(setting)
    cfg = config()
    init_worker(episode, RUN_SEED)
    genomes = [to_neat(g) for g, _ in jobs[:SPLIT_GENOMES[setting]]]
    inside, calls, step = [0.0], [0], mujoco.mj_step

    def timed(*args, **kwargs):
        t = time.thread_time()
        step(*args, **kwargs)
        inside[0] += time.thread_time() - t
        calls[0] += 1

    mujoco.mj_step = timed
    eval_genome(genomes[0], cfg)              # warm up: the environment
    inside[0], calls[0] = 0.0, 0
    t = time.thread_time()
    for g in genomes:
        eval_genome(g, cfg)
    total = time.thread_time() - t
    return {"physics_us": inside[0] / calls[0] * 1e6,
            "python_us": (total - inside[0]) / calls[0] * 1e6, "cpu_us": total / calls[0] * 1e6}


def child(argv: list[str]) -> None:
    what, setting = argv[0], argv[1]
    if what == "ours":
        out = run_ours(setting, int(argv[2]))
    elif what == "split":
        out = run_split(setting, int(argv[2]))
    elif what == "neat-split":
        out = run_neat_split(setting)
    elif what == "physics":
        out = run_physics(setting, argv[2], argv[3] == "lean")
    elif what == "ceiling":
        out = run_ceiling(setting, int(argv[2]), argv[3], int(argv[4]), argv[5] == "lean")
    else:
        out = run_neat_python(setting)
    print(json.dumps(out))


def keep_least(best: dict, key, result: dict, measure: str) -> None:
    """Best of the repeats: the run with the least `measure` (the others met more load)."""
    if key not in best or result[measure] < best[key][measure]:
        best[key] = result


def spawn(*args) -> dict:
    proc = subprocess.run([sys.executable, __file__, "--child", *map(str, args)],
                          capture_output=True, text=True, check=True)
    return json.loads(proc.stdout.strip().splitlines()[-1])


# ------------------------------------------------------------------------ parent
def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--write", action="store_true", help="update bench/RESULTS.md")
    args = parser.parse_args()
    lines = ["| episodes | K | steps | ours steps/s | ceiling steps/s (one Batch, lean) | "
             "ours / ceiling | ceiling steps/s (ours' two lanes, lean) | ours / that | "
             "ceiling steps/s (one Batch, gymnasium's physics) | ours / that | "
             "neat-python steps/s | ours / neat-python | peak RSS ours (MB) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    rss_neat = []
    physics = ["| episodes | gymnasium's configuration (us/step) | lean (us/step) | gain |",
               "|---|---|---|---|"]
    splits = ["| episodes | K | ours: physics | ours: Python | Python / physics | "
              "bound on ours / ceiling | neat-python: physics | neat-python: the rest | "
              "neat-python CPU / ours |", "|---|---|---|---|---|---|---|---|---|"]
    tmp = tempfile.TemporaryDirectory()
    for setting in SETTINGS:
        recorded = Path(tmp.name) / "controls.npz"
        record_controls(setting, recorded)
        best: dict = {}
        for _ in range(args.repeats):      # interleaved, so that load drifts hit all alike
            for slots in (64, 256):
                ours = spawn("ours", setting, slots)
                assert np.load(recorded)["lengths"].tolist() == ours["lengths"], \
                    "the ceiling would replay other episodes than ours"
                keep_least(best, ("ours", slots), ours, "seconds")
                keep_least(best, ("ceiling", slots),
                           spawn("ceiling", setting, slots, recorded, 1, "lean"), "seconds")
                keep_least(best, ("lanes", slots),
                           spawn("ceiling", setting, slots, recorded, 2, "lean"), "seconds")
                keep_least(best, ("gym ceiling", slots),
                           spawn("ceiling", setting, slots, recorded, 1, "gymnasium"),
                           "seconds")
                keep_least(best, ("split", slots), spawn("split", setting, slots), "cpu_us")
            for physics_kind in ("gymnasium", "lean"):
                keep_least(best, physics_kind,
                           spawn("physics", setting, recorded, physics_kind), "us")
            keep_least(best, "neat", spawn("neat", setting), "seconds")
            keep_least(best, "neat-split", spawn("neat-split", setting), "cpu_us")
        physics.append(f"| {setting} | {best['gymnasium']['us']:.1f} | "
                       f"{best['lean']['us']:.1f} | "
                       f"{best['gymnasium']['us'] / best['lean']['us']:.3f}x |")
        neat_split = best["neat-split"]
        for slots in (64, 256):
            split = best[("split", slots)]
            splits.append(f"| {setting} | {slots} | {split['physics_us']:.1f} | "
                          f"{split['python_us']:.1f} | "
                          f"{split['python_us'] / split['physics_us']:.1%} | "
                          f"{split['physics_us'] / split['cpu_us']:.1%} | "
                          f"{neat_split['physics_us']:.1f} | {neat_split['python_us']:.1f} | "
                          f"{neat_split['cpu_us'] / split['cpu_us']:.2f}x |")
        steps = best[("ours", 64)]["steps"]
        same = best["neat"]["returns"] == best[("ours", 64)]["returns"]
        neat_rate = steps / best["neat"]["seconds"]
        rss_neat.append((setting, best["neat"]["rss_mb"], best["neat"]["worker_rss_mb"]))
        for slots in (64, 256):
            ours, ceiling = best[("ours", slots)], best[("ceiling", slots)]
            rate, ceil_rate = steps / ours["seconds"], steps / ceiling["seconds"]
            lanes_rate = steps / best[("lanes", slots)]["seconds"]
            gym_rate = steps / best[("gym ceiling", slots)]["seconds"]
            lines.append(f"| {setting} | {slots} | {steps} | {rate:,.0f} | {ceil_rate:,.0f} | "
                         f"{rate / ceil_rate:.1%} | {lanes_rate:,.0f} | "
                         f"{rate / lanes_rate:.1%} | {gym_rate:,.0f} | {rate / gym_rate:.1%} | "
                         f"{neat_rate:,.0f}"
                         f"{'' if same else ' (returns differ!)'} | "
                         f"{rate / neat_rate:.2f}x | {ours['rss_mb']:.0f} |")
    notes = "\n".join(f"- neat-python peak RSS, {s}: main process {m:.0f} MB, each of "
                      f"{os.cpu_count()} workers up to {w:.0f} MB" for s, m, w in rss_neat)
    table = "\n".join(lines)
    split_table = "\n".join(splits)
    physics_table = "\n".join(physics)
    print(table)
    print(notes)
    print(physics_table)
    print(split_table)
    if args.write:
        from machine import describe
        update = __import__("bench_results").update_section
        update("Rollouts", "## Rollouts\n\n"
               f"`python bench/bench_rollout.py --repeats {args.repeats} --write`, "
               f"{describe()}\n\n" + __doc__.split("\n\n")[1] + "\n\n" + table + "\n\n" +
               notes + "\n\n" + PHYSICS_NOTE + "\n\n" + physics_table + "\n\n" +
               SPLIT_NOTE + "\n\n" + split_table)


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "--child":
        child(sys.argv[2:])
    else:
        main()
