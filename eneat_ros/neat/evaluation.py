"""What an evaluator hands back for one genome: the currency of the ask/tell seam."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping


@dataclass(frozen=True)
class Evaluation:
    """The outcome of evaluating genome `key`.

    `behaviour` is the behaviour descriptor used for the population's diversity (Walker2d: the
    Independent Leg reward and the final torso x / 7, as in the paper). `metrics` carries
    whatever else the evaluator measured (gymnasium return, distance, steps); it is stored with
    the genome so a champion file can record it. A non-empty `error` means the genome could
    not be evaluated; evolution then treats it as the worst fitness.
    """

    key: int
    fitness: float
    behaviour: tuple[float, ...] = ()
    metrics: Mapping[str, float] = field(default_factory=dict)
    error: str = ""
