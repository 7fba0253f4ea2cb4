"""The `eneat` command: train locally, launch the ROS graph, replay a champion, and tools.

Every subcommand validates its input before doing any work and exits with status 2 and a
one-line reason on bad input (a config key, a damaged file), never a traceback.
"""
from __future__ import annotations

import argparse
import logging
import math
import sys
from pathlib import Path

from .neat.checkpoint import CheckpointError
from .neat.config import ConfigError
from .neat.genome import GenomeError

PACKAGE_CONFIG = Path(__file__).resolve().parents[1] / "config"


def _progress(best: float, mean: float, diversity: float, species: int, evaluations: int,
              rate: float) -> str:
    """The progress bar's text for a generation (train and launch show the same). Three
    significant digits: early Independent Leg fitness is often 1e-5 or less."""
    return (f"best {best:.3g} mean {mean:.3g} div {diversity:.3g} species {species} "
            f"evals {evaluations} ({rate:.0f}/s)")


def _train(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from .run_config import RunConfig
    from .run_dir import RunDirectory
    from .training import train

    config = RunConfig.from_file(args.config, seed=args.seed, max_generations=args.generations,
                                 max_evaluations=args.evaluations)
    run_dir = RunDirectory(args.run_dir or Path("runs") / Path(args.config).stem)
    total = config.neat.max_generations or None
    with tqdm(total=total, unit="gen", dynamic_ncols=True, disable=args.quiet) as bar:
        def on_generation(line: dict) -> None:
            bar.update(1)
            bar.set_postfix_str(_progress(
                line["best_fitness"], line["mean_fitness"], line["diversity"],
                len(line["species"]), line["evaluations"], line["evaluations_per_second"]))
        evo = train(config, run_dir, resume=args.resume, slots=args.slots, threads=args.threads,
                    on_generation=on_generation)
    champ = evo.champion
    print(f"done: {len(evo.history)} generations, {evo.evaluations} evaluations; champion "
          f"{champ.key} fitness {champ.fitness:.4g}\nchampion: {run_dir.champion_path}")
    return 0


def _launch(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from .launcher import launch
    from .run_config import RunConfig
    from .run_dir import RunDirectory

    # Validate here, before any process starts: a bad key is one line, not three node logs.
    config = RunConfig.from_file(args.config, seed=args.seed, max_generations=args.generations,
                                 max_evaluations=args.evaluations)
    run_dir = RunDirectory(args.run_dir or Path("runs") / f"{Path(args.config).stem}-ros")
    run_dir.check_resumable(args.resume)
    params = {"config_file": str(Path(args.config).resolve()), "seed": config.seed,
              "max_generations": config.neat.max_generations,
              "max_evaluations": config.neat.max_evaluations,
              "run_dir": str(run_dir.path.resolve()), "resume": args.resume}
    with tqdm(total=config.neat.max_generations or None, unit="gen", dynamic_ncols=True,
              disable=args.quiet) as bar:
        def on_stats(msg) -> None:
            bar.n = msg.generation + 1
            bar.set_postfix_str(_progress(
                msg.best_fitness, msg.mean_fitness, msg.diversity, msg.species_count,
                msg.evaluations, msg.evaluations_per_second))
            bar.refresh()
        code = launch(params, args.simulators, slots=args.slots, threads=args.threads,
                      on_stats=on_stats)
    if code != 0:
        print(f"eneat launch: the evolver exited with status {code}; see "
              f"{run_dir.path / 'logs' / 'evolver.log'}", file=sys.stderr)
        return code
    print(f"done; champion: {run_dir.champion_path}")
    return 0


def _replay(args: argparse.Namespace) -> int:
    from .neat.champion import read_champion
    from .sim.rollout import champion_episode, rollout_gymnasium

    champ = read_champion(args.champion)
    episode, seed = champion_episode(champ, args.champion)
    replayed = rollout_gymnasium(champ.genome, seed, episode)
    if replayed.error:
        raise GenomeError(f"{args.champion}: {replayed.error}")
    rows = [("fitness", champ.fitness, replayed.fitness)]
    rows += [(k, champ.metrics.get(k, math.nan), replayed.metrics[k])
             for k in ("gym_return", "distance", "steps")]
    print(f"{'metric':<12} {'recorded':>22} {'replayed':>22}")
    same = True
    for name, recorded, now in rows:
        ok = recorded == now
        same &= ok
        print(f"{name:<12} {recorded!r:>22} {now!r:>22} {'' if ok else '  DIFFERENT'}")
    print("identical" if same else "MISMATCH: the replay does not reproduce the record")
    return 0 if same else 1


# --- experiments and visualisation (eneat_ros.experiment, eneat_ros.viz) -----------------
def _experiment(args: argparse.Namespace) -> int:
    from .experiment.figures import write_figures
    from .experiment.report import write_reports
    from .experiment.runner import Manifest, run_experiment

    manifest = Manifest(tuple(a.strip() for a in args.algorithms.split(",") if a.strip()),
                        args.trials, args.budget, args.seed, args.reward)
    out = Path(args.out)
    failures = run_experiment(manifest, out, jobs=args.jobs, slots=args.slots,
                              threads=args.threads, quiet=args.quiet)
    report = write_reports(manifest, out, failures)
    if report is None:
        print(f"eneat experiment: no trial finished; failures: {failures}", file=sys.stderr)
        return 1
    write_figures(report["data"], out)
    print(f"{out}: table1.md, effort.md, heldout.md, figure4.png"
          + (f"; {len(failures)} trial(s) failed: {', '.join(sorted(failures))}"
             if failures else ""))
    return 1 if failures else 0


def _plot(args: argparse.Namespace) -> int:
    from .viz.plot import plot_run

    plot_run(args.run_dir, args.output)
    print(args.output)
    return 0


def _render(args: argparse.Namespace) -> int:
    from .viz.render import render_champion

    r = render_champion(args.champion, args.output, fps=args.fps, max_frames=args.max_frames,
                        width=args.width, height=args.height)
    print(f"{args.output}: {r['frames']} frames of a {r['steps']}-step episode, distance "
          f"{r['distance']:.2f} m, fitness {r['fitness']:.4f} (recorded "
          f"{r['recorded_fitness']:.4f})")
    return 0


def _draw(args: argparse.Namespace) -> int:
    from .neat.champion import read_champion
    from .viz.draw import draw_network

    draw_network(read_champion(args.champion).genome, args.output)
    print(args.output)
    return 0


def _add_experiment_commands(sub) -> None:
    from .experiment.budgets import ALGORITHMS, BUDGETS

    p = sub.add_parser("experiment", help="every algorithm x trial under a named budget, "
                       "then Table 1, Figure 4, effort and held-out reports",
                       description="Run (or continue) an experiment into --out; rerunning "
                       "the same command resumes it.")
    p.add_argument("--algorithms", default=",".join(ALGORITHMS),
                   help=f"comma-separated, of {', '.join(ALGORITHMS)}")
    p.add_argument("--trials", type=int, default=10, help="trials per algorithm")
    p.add_argument("--budget", required=True, help=f"one of {', '.join(BUDGETS)}")
    p.add_argument("--out", required=True, help="experiment directory")
    p.add_argument("--seed", type=int, default=0, help="experiment seed (trial seeds derive "
                   "from it)")
    p.add_argument("--jobs", type=int, default=0, help="trials run at once (0: one per core)")
    p.add_argument("--reward", default="independent_leg", choices=("independent_leg", "gym"),
                   help="the fitness")
    p.add_argument("--slots", type=int, default=32, help="simulations stepped at once per "
                   "trial")
    p.add_argument("--threads", type=int, default=1, help="physics threads per trial")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_experiment)

    p = sub.add_parser("plot", help="a run's fitness, diversity and species over generations")
    p.add_argument("run_dir", help="a run directory (with stats.jsonl)")
    p.add_argument("-o", "--output", required=True, help="image file (e.g. .png)")
    p.set_defaults(func=_plot)

    p = sub.add_parser("render", help="the champion walking, as a GIF (or MP4), headless")
    p.add_argument("champion", help="a champion.json")
    p.add_argument("-o", "--output", required=True, help=".gif (or .mp4 with imageio-ffmpeg)")
    p.add_argument("--fps", type=int, default=25, help="frames per second (the episode plays "
                   "at real speed)")
    p.add_argument("--max-frames", type=int, default=125, help="at most this many frames")
    p.add_argument("--width", type=int, default=320)
    p.add_argument("--height", type=int, default=240)
    p.set_defaults(func=_render)

    p = sub.add_parser("draw", help="the champion's network topology as an image")
    p.add_argument("champion", help="a champion.json")
    p.add_argument("-o", "--output", required=True, help="image file (e.g. .png)")
    p.set_defaults(func=_draw)
# --- end of experiments and visualisation ---------------------------------------------


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="eneat", description="eNEAT neuroevolution of "
                                     "Walker2d controllers: local training and tools.")
    parser.add_argument("-v", "--verbose", action="store_true", help="log more")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("train", help="evolve locally, in one process, with the batched "
                       "evaluator", description="Evolve Walker2d controllers in this process.")
    p.add_argument("--config", required=True, help="preset YAML (flat or ROS parameter file), "
                   f"e.g. {PACKAGE_CONFIG / 'nc_eneat.yaml'}")
    stop = p.add_mutually_exclusive_group()
    stop.add_argument("--generations", type=int, help="stop after N generations")
    stop.add_argument("--evaluations", type=int, help="stop after N evaluations")
    p.add_argument("--seed", type=int, help="run seed (default: the config's, else 0)")
    p.add_argument("--run-dir", help="where checkpoints, stats and champion.json go "
                   "(default: runs/<config name>)")
    p.add_argument("--resume", action="store_true", help="continue the run in --run-dir")
    p.add_argument("--slots", type=int, default=64, help="simulations stepped at once")
    p.add_argument("--threads", type=int, default=0, help="physics threads (0: all cores)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_train)

    p = sub.add_parser("launch", help="run the ROS graph: evolver + N simulators on a ROS "
                       "domain of their own", description="Start the evolver and N simulator "
                       "processes (real DDS), show progress from eneat/population_stats, stop "
                       "them all at the end or on Ctrl-C.")
    p.add_argument("--config", required=True, help="preset YAML")
    p.add_argument("--simulators", type=int, default=2, help="simulator processes")
    stop = p.add_mutually_exclusive_group()
    stop.add_argument("--generations", type=int, help="stop after N generations")
    stop.add_argument("--evaluations", type=int, help="stop after N evaluations")
    p.add_argument("--seed", type=int, help="run seed")
    p.add_argument("--run-dir", help="run directory (default: runs/<config name>-ros)")
    p.add_argument("--resume", action="store_true", help="continue the run in --run-dir")
    p.add_argument("--slots", type=int, default=64, help="slots per simulator")
    p.add_argument("--threads", type=int, default=0,
                   help="physics threads per simulator (0: cores / simulators)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_launch)

    p = sub.add_parser("replay", help="re-run a champion in plain gymnasium and compare",
                       description="Replay champion.json in gymnasium.make('Walker2d-v5') and "
                       "print recorded and replayed metrics side by side; exit 1 if they differ.")
    p.add_argument("champion", help="a champion.json")
    p.set_defaults(func=_replay)
    _add_experiment_commands(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    try:
        return args.func(args)
    except (ConfigError, CheckpointError, GenomeError) as exc:
        print(f"eneat {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"eneat {args.command}: interrupted; the last completed generation is saved",
              file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
