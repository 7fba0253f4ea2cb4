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
            bar.set_postfix_str(
                f"best {line['best_fitness']:.3f} mean {line['mean_fitness']:.3f} "
                f"div {line['diversity']:.3f} species {len(line['species'])} "
                f"evals {line['evaluations']} ({line['evaluations_per_second']:.0f}/s)")
        evo = train(config, run_dir, resume=args.resume, slots=args.slots, threads=args.threads,
                    on_generation=on_generation)
    champ = evo.champion
    print(f"done: {len(evo.history)} generations, {evo.evaluations} evaluations; champion "
          f"{champ.key} fitness {champ.fitness:.4f}\nchampion: {run_dir.champion_path}")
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
    if run_dir.checkpoint_path.exists() and not args.resume:
        raise ConfigError(f"{run_dir.path} already holds a run (checkpoint.json): pass "
                          "--resume, or choose another --run-dir")
    params = {"config_file": str(Path(args.config).resolve()), "seed": config.seed,
              "max_generations": config.neat.max_generations,
              "max_evaluations": config.neat.max_evaluations,
              "run_dir": str(run_dir.path.resolve()), "resume": args.resume}
    with tqdm(total=config.neat.max_generations or None, unit="gen", dynamic_ncols=True,
              disable=args.quiet) as bar:
        def on_stats(msg) -> None:
            bar.n = msg.generation + 1
            bar.set_postfix_str(
                f"best {msg.best_fitness:.3f} mean {msg.mean_fitness:.3f} "
                f"div {msg.diversity:.3f} species {msg.species_count} evals {msg.evaluations} "
                f"({msg.evaluations_per_second:.0f}/s)")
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
    from .sim.config import EpisodeConfig
    from .sim.rollout import rollout_gymnasium

    champ = read_champion(args.champion)
    settings = dict(champ.evaluation)
    seed = settings.pop("episode_seed", None)
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise CheckpointError(f"{args.champion}: evaluation.episode_seed missing or not an integer")
    episode = EpisodeConfig.from_mapping(settings, f"{args.champion}: evaluation")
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
