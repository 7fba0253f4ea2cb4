"""A run directory: what a training run leaves behind, the same for `eneat train` and the
ROS evolver.

    config.yaml       the full configuration used (every key, defaults included)
    stats.jsonl       one line per generation: the generation's statistics, plus wall time
    checkpoint.json   the evolution state after the last completed generation (atomic)
    champion.json     the best genome so far, with what it scored and how to replay it

A directory that already holds a run is only reopened with `resume`; resuming continues
from the checkpoint bit-identically, and may only change the stopping condition.
"""
from __future__ import annotations

import json
import logging
import math
import time
from pathlib import Path

import yaml

from .neat.champion import Champion, read_champion, write_champion
from .neat.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from .neat.config import ConfigError
from .neat.evolution import Evolution, GenerationStats
from .run_config import RunConfig
from .sim.seeds import episode_seed

log = logging.getLogger(__name__)

TIMING_KEYS = ("elapsed_s", "evaluations_per_second")


class RunDirectory:
    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.config_path = self.path / "config.yaml"
        self.stats_path = self.path / "stats.jsonl"
        self.checkpoint_path = self.path / "checkpoint.json"
        self.champion_path = self.path / "champion.json"
        self._started = time.monotonic()
        self._elapsed_before = 0.0
        self._last = (self._started, 0)

    def open(self, config: RunConfig, resume: bool = False) -> Evolution:
        """A new Evolution, or (resume) the one in the checkpoint. Raises ConfigError when the
        directory holds a different run or a run without `resume`, CheckpointError when its
        files are damaged; nothing on disk is changed before the checks pass."""
        self.check_resumable(resume)
        if self.checkpoint_path.exists():
            return self._resume(config)
        if resume:
            log.info("%s: no checkpoint yet, starting a new run", self.path)
        self.path.mkdir(parents=True, exist_ok=True)
        self.config_path.write_text(yaml.safe_dump(config.to_mapping(), sort_keys=True))
        self.stats_path.write_text("")
        return Evolution(config.neat, config.seed)

    def check_resumable(self, resume: bool) -> None:
        """Refuse to start a new run over an existing one (ConfigError)."""
        if self.checkpoint_path.exists() and not resume:
            raise ConfigError(f"{self.path} already holds a run (checkpoint.json): resume "
                              "it, or choose another run directory")

    def _resume(self, config: RunConfig) -> Evolution:
        evo = load_checkpoint(self.checkpoint_path)
        saved = self.saved_config()
        changed = saved.differences(config)
        if changed:
            before, after = saved.to_mapping(), config.to_mapping()
            what = ", ".join(f"{k}: {before[k]!r} -> {after[k]!r}" for k in changed)
            raise ConfigError(f"{self.path}: resuming with a different configuration ({what});"
                              " only the stopping condition may change")
        if evo.config != saved.neat:
            raise CheckpointError(f"{self.checkpoint_path}: does not match {self.config_path}")
        merged = saved.with_stop(config)
        evo.extend(merged.neat)
        self.config_path.write_text(yaml.safe_dump(merged.to_mapping(), sort_keys=True))
        lines = self.read_stats()[:len(evo.history)]
        self._elapsed_before = lines[-1].get("elapsed_s", 0.0) if lines else 0.0
        # Lines past the checkpoint (a crash between the two writes) are dropped; lines the
        # checkpoint has but the file lacks are restored without timing.
        for s in evo.history[len(lines):]:
            lines.append({**s.to_dict(), "elapsed_s": math.nan, "evaluations_per_second": math.nan})
        self.stats_path.write_text("".join(json.dumps(line) + "\n" for line in lines))
        self._last = (time.monotonic(), evo.evaluations)
        return evo

    def saved_config(self) -> RunConfig:
        try:
            mapping = yaml.safe_load(self.config_path.read_text())
        except OSError as exc:
            raise CheckpointError(f"{self.config_path}: cannot read ({exc.strerror})") from exc
        except yaml.YAMLError as exc:
            raise CheckpointError(f"{self.config_path}: not valid YAML: {exc}") from exc
        return RunConfig.from_mapping(mapping, str(self.config_path))

    def record(self, evo: Evolution, stats: GenerationStats, config: RunConfig,
               run_id: str = "") -> dict:
        """After a generation: checkpoint, champion (if it improved), a stats line. Returns
        the stats line (with wall time and evaluations per second)."""
        now = time.monotonic()
        since, evals_then = self._last
        self._last = (now, stats.evaluations)
        line = {**stats.to_dict(),
                "elapsed_s": self._elapsed_before + now - self._started,
                "evaluations_per_second": (stats.evaluations - evals_then) / max(now - since, 1e-9)}
        save_checkpoint(evo, self.checkpoint_path)
        if stats.champion_improved:
            write_champion(self.champion_path, champion_of(evo, config, run_id))
        with self.stats_path.open("a") as f:
            f.write(json.dumps(line) + "\n")
        return line

    def read_stats(self) -> list[dict]:
        if not self.stats_path.exists():
            return []
        lines = []
        for n, text in enumerate(self.stats_path.read_text().splitlines(), 1):
            try:
                lines.append(json.loads(text))
            except json.JSONDecodeError as exc:
                raise CheckpointError(f"{self.stats_path}:{n}: not JSON ({exc})") from exc
        return lines

    def champion(self) -> Champion:
        return read_champion(self.champion_path)


def champion_of(evo: Evolution, config: RunConfig, run_id: str = "") -> Champion:
    """The champion file content: everything needed to replay it in plain gymnasium."""
    record = evo.champion_record()
    genome = evo.champion
    return Champion(
        genome=genome, fitness=genome.fitness, behaviour=record.behaviour,
        metrics=record.metrics,
        evaluation={**config.episode.to_mapping(),
                    "episode_seed": episode_seed(config.seed, genome.key)},
        run={"seed": config.seed, "strategy": config.neat.strategy, "run_id": run_id,
             "generation": record.generation})


def deterministic_stats(lines: list[dict]) -> list[dict]:
    """Stats lines without wall-time fields: what two runs of one config must agree on."""
    return [{k: v for k, v in line.items() if k not in TIMING_KEYS} for line in lines]
