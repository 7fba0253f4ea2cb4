"""The algorithms an experiment compares and the named budgets it runs them under.

An algorithm is one of the presets in `config/` (the paper's three); a budget overrides only
how big and how long (population, episode length, evaluations) on top of it, so the three
algorithms of one experiment always differ exactly as the presets do.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..neat.config import ConfigError

PRESETS = Path(__file__).resolve().parents[2] / "config"

# name -> the paper's label
ALGORITHMS = {"nc_eneat": "NC-eNEAT", "cc_eneat": "CC-eNEAT", "nc_neat": "NC-NEAT"}


@dataclass(frozen=True)
class Budget:
    population_size: int
    max_steps: int
    max_evaluations: int
    about: str

    def overrides(self) -> dict:
        return {"population_size": self.population_size, "max_steps": self.max_steps,
                "max_evaluations": self.max_evaluations}


BUDGETS = {
    # Seconds per trial: a test of the whole pipeline, not of evolution.
    "smoke": Budget(16, 100, 160, "pipeline test: 3 algorithms x 2 trials in well under a "
                    "minute"),
    # A quarter of an hour: the gym-reward comparison, whose walkers learn to stand and so
    # run every episode to its 1000 steps (several times small's cost per evaluation).
    "tiny": Budget(30, 1000, 3000, "2 algorithms x 2 trials in about 15 minutes on 2 cores"),
    # The README's published table: what fits ~35 minutes of these 2 shared cores for
    # 3 algorithms x 4 trials (2 trials at a time; measured cost in docs/REPLICATION.md).
    "small": Budget(50, 1000, 8000, "3 algorithms x 4 trials in about 35 minutes on 2 "
                    "cores"),
    # The paper's set-up (section 4): population 200, 5000 control steps, frame skip 4 (the
    # presets' own). Its stopping condition reads "20,000 evaluations", but that is 100
    # generations of 200 while its curves run to generation ~5000 and NC-NEAT first reaches
    # the threshold at generation 1662; we read it as 5000 generations of 200 evaluations.
    "paper": Budget(200, 5000, 1_000_000, "the paper's: population 200, 5000 steps, 5000 "
                    "generations of 200 evaluations"),
}


def algorithm_preset(name: str) -> Path:
    if name not in ALGORITHMS:
        raise ConfigError(f"unknown algorithm {name!r}; known: {', '.join(ALGORITHMS)}")
    return PRESETS / f"{name}.yaml"


def budget(name: str) -> Budget:
    if name not in BUDGETS:
        raise ConfigError(f"unknown budget {name!r}; known: {', '.join(BUDGETS)}")
    return BUDGETS[name]
