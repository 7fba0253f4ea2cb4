"""The champion file: a versioned, self-contained JSON record of the best genome of a run.

It holds the genome, what it scored (fitness, behaviour and the evaluator's metrics), how it
was evaluated (the evaluator's settings, e.g. env kwargs, reward and episode seed, as an opaque
mapping that the evaluator validates) and where it came from (run seed, strategy, generation),
so that `eneat replay` can reproduce it exactly with nothing else at hand.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from .checkpoint import CheckpointError, atomic_write_json, read_json
from .genome import Genome, GenomeError

CHAMPION_FORMAT = "eneat_ros/champion"
CHAMPION_VERSION = 1


@dataclass
class Champion:
    genome: Genome
    fitness: float
    behaviour: tuple[float, ...] = ()
    metrics: dict = field(default_factory=dict)
    evaluation: dict = field(default_factory=dict)
    run: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"format": CHAMPION_FORMAT, "version": CHAMPION_VERSION,
                "genome": self.genome.to_dict(), "fitness": self.fitness,
                "behaviour": list(self.behaviour), "metrics": self.metrics,
                "evaluation": self.evaluation, "run": self.run}

    @classmethod
    def from_dict(cls, data: object, where: str = "champion") -> "Champion":
        if not isinstance(data, dict) or data.get("format") != CHAMPION_FORMAT:
            raise GenomeError(f"{where}: not an eneat_ros champion (no format "
                              f"{CHAMPION_FORMAT!r})")
        if data.get("version") != CHAMPION_VERSION:
            raise GenomeError(f"{where}: champion version {data.get('version')!r}; this "
                              f"eneat_ros reads version {CHAMPION_VERSION}")
        genome = Genome.from_dict(data.get("genome"), f"{where}.genome")
        fitness = data.get("fitness")
        if isinstance(fitness, bool) or not isinstance(fitness, (int, float)) \
                or not math.isfinite(fitness):
            raise GenomeError(f"{where}.fitness: expected a finite number, got {fitness!r}")
        genome.fitness = float(fitness)
        behaviour = data.get("behaviour", [])
        if not isinstance(behaviour, list) or not all(
                isinstance(b, (int, float)) and not isinstance(b, bool) for b in behaviour):
            raise GenomeError(f"{where}.behaviour: expected a list of numbers")
        parts = {}
        for name in ("metrics", "evaluation", "run"):
            part = data.get(name, {})
            if not isinstance(part, dict):
                raise GenomeError(f"{where}.{name}: expected an object")
            parts[name] = part
        return cls(genome, float(fitness), tuple(float(b) for b in behaviour), **parts)


def write_champion(path: str | Path, champion: Champion) -> None:
    atomic_write_json(path, champion.to_dict())


def read_champion(path: str | Path) -> Champion:
    try:
        return Champion.from_dict(read_json(path, "champion file"), str(path))
    except GenomeError as exc:
        raise CheckpointError(str(exc)) from exc
