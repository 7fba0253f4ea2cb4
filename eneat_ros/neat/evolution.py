"""The ask/tell seam: evolution driven from outside, like CMA-ES or evosax.

    evo = Evolution(config, seed)
    while not evo.done:
        genomes = evo.ask()              # those still waiting for a fitness
        evo.tell(evaluate(genomes))      # any order, any grouping; duplicates ignored

The algorithm never calls an evaluator, so the same object runs in-process (`eneat train`) and
inside the ROS evolver, with results arriving over DDS from many simulators. All randomness
comes from one seeded numpy Generator and is consumed only when a generation completes, in
key order, so the same config and seed give bit-identical populations whatever the order,
grouping, or timing of `tell`.

A generation is one round of evaluations:
- generation 0 evaluates the initial population (both strategies);
- canonical NEAT then evaluates each new (mu, lambda) population (elites keep their fitness);
- eNEAT evaluates lambda offspring per generation, then merges them with the parents.
"""
from __future__ import annotations

import gc
import logging
import math
import statistics
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from typing import Iterable

import numpy as np

from .config import NeatConfig
from .diversity import diversity
from .evaluation import Evaluation
from .genome import Genome
from .innovation import InnovationTracker
from .mutation import initial_genome
from .reproduction import canonical_reproduce, eneat_breed, eneat_select, rank
from .species import SpeciesSet
from .stagnation import update_stagnation

log = logging.getLogger(__name__)

STATE_FORMAT = "eneat_ros/evolution-state"
STATE_VERSION = 1


@contextmanager
def _collector_paused():
    """Completing a generation allocates tens of thousands of small gene objects, none in a
    cycle, and the cyclic garbage collector would scan them (and, in its older generations,
    the whole population) dozens of times meanwhile. Pause it, then collect the youngest
    generation once: about half the collector's time per generation. A collector the caller
    disabled stays disabled."""
    if not gc.isenabled():
        yield
        return
    gc.disable()
    try:
        yield
    finally:
        gc.enable()
        gc.collect(0)


class UnknownGenomeError(KeyError):
    """A result for a genome id this run never asked about."""


@dataclass(frozen=True)
class SpeciesStats:
    key: int
    size: int
    best_fitness: float


@dataclass(frozen=True)
class GenerationStats:
    generation: int
    evaluations: int
    best_fitness: float
    mean_fitness: float
    std_fitness: float
    diversity: float
    species: tuple[SpeciesStats, ...]
    best_key: int
    champion_key: int
    champion_fitness: float
    champion_improved: bool
    failed_evaluations: int = 0

    @property
    def species_count(self) -> int:
        return len(self.species)

    def to_dict(self) -> dict:
        d = asdict(self)
        d["species"] = [asdict(s) for s in self.species]
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "GenerationStats":
        return cls(**{**d, "species": tuple(SpeciesStats(**s) for s in d["species"])})


@dataclass
class Record:
    """What is known about an evaluated genome besides its fitness."""
    behaviour: tuple[float, ...] = ()
    metrics: dict = field(default_factory=dict)
    generation: int = 0


class Evolution:
    def __init__(self, config: NeatConfig, seed: int):
        self.config = config
        self.seed = int(seed)
        self.rng = np.random.default_rng(self.seed)
        self.tracker = InnovationTracker(config.num_inputs, config.num_outputs)
        self.species_set = SpeciesSet()
        self.generation = 0
        self.evaluations = 0
        self.next_key = 0
        self.population: dict[int, Genome] = {}
        self.pending: dict[int, Genome] = {}
        self.offspring: dict[int, Genome] = {}      # eNEAT: evaluated, waiting to be merged
        self.records: dict[int, Record] = {}
        self.history: list[GenerationStats] = []
        self.champion: Genome | None = None
        self.ignored_results = 0
        self._failed = 0
        self._new_population()

    # ----------------------------------------------------------------------- the seam
    @property
    def done(self) -> bool:
        c = self.config
        if not self.history:
            return False
        last = self.history[-1]
        return ((c.max_generations and len(self.history) >= c.max_generations)
                or (c.max_evaluations and self.evaluations >= c.max_evaluations)
                or last.champion_fitness >= c.fitness_threshold)

    def ask(self) -> list[Genome]:
        """The genomes of this generation still waiting for a fitness, in key order. Treat
        them as read-only."""
        return [] if self.done else [self.pending[k] for k in sorted(self.pending)]

    def extend(self, config: NeatConfig) -> None:
        """Continue under `config`, which may differ only in its stopping condition (the
        caller checks that): a run that had stopped breeds its next generation now, exactly
        as it would have without the stop."""
        self.config = config
        if not self.done and not self.pending and self.history:
            self._breed()

    def is_pending(self, key: int) -> bool:
        return key in self.pending

    def tell(self, results: Iterable[Evaluation]) -> list[GenerationStats]:
        """Record results. A result for a genome already told (or from an earlier generation)
        is ignored and counted; one for an id never handed out raises UnknownGenomeError and
        nothing of the call is applied. Returns the stats of a generation this completed."""
        results = list(results)
        unknown = sorted({r.key for r in results
                          if r.key not in self.pending and not 0 <= r.key < self.next_key})
        if unknown:
            raise UnknownGenomeError(f"results for genome ids never asked for: {unknown}")
        applied = 0
        for r in results:
            genome = self.pending.pop(r.key, None)
            if genome is None:
                self.ignored_results += 1
                continue
            applied += 1
            fitness = float(r.fitness)
            if r.error or not math.isfinite(fitness):
                log.warning("genome %d: %s; counted as the worst fitness", r.key,
                            r.error or f"non-finite fitness {fitness}")
                fitness = -math.inf
                self._failed += 1
            genome.fitness = fitness
            self.records[r.key] = Record(tuple(float(b) for b in r.behaviour), dict(r.metrics),
                                         self.generation)
            self.evaluations += 1
        if self.pending or not applied:
            return []
        with _collector_paused():
            return [self._complete_generation()]

    # ----------------------------------------------------------------------- generations
    def _new_key(self) -> int:
        key = self.next_key
        self.next_key += 1
        return key

    def _new_population(self) -> None:
        """Generation 0 (or a restart after complete extinction): random minimal genomes."""
        self.tracker.new_generation()
        for _ in range(self.config.population_size):
            g = initial_genome(self._new_key(), self.rng, self.config, self.tracker)
            self.population[g.key] = g
            self.pending[g.key] = g
        self.species_set.speciate(self.population, self.generation, self.config,
                                  keep_representatives=False)

    def _complete_generation(self) -> GenerationStats:
        in_play = {**self.population, **self.offspring}
        _replace_failed([g for k, g in in_play.items()
                         if k in self.records and self.records[k].generation == self.generation],
                        in_play)
        if self.offspring:
            self._merge_offspring()
        stats = self._stats()
        self.history.append(stats)
        self._failed = 0
        self.generation += 1
        if not self.done:
            self._breed()
        return stats

    def _merge_offspring(self) -> None:
        """eNEAT: once b generations of offspring are buffered, merge them with the parents,
        re-speciate the pool and keep the best T% of every species."""
        c = self.config
        if self.generation % c.offspring_buffer_generations:
            return
        pool = {**self.population, **self.offspring}
        self.species_set.speciate(pool, self.generation, c, keep_representatives=True)
        # With a buffer the pool holds mu + b*lambda genomes; scale T so that mu remain.
        fraction = c.selection_fraction * (c.population_size + c.offspring_size) / (
            c.population_size + c.offspring_buffer_generations * c.offspring_size)
        self.population = eneat_select(pool, self.species_set, c.population_size,
                                       min(1.0, fraction), self.rng)
        self.offspring = {}
        self._forget_dead()

    def _breed(self) -> None:
        c = self.config
        stagnant = update_stagnation(self.species_set, self.population, self.generation, c)
        for sid in stagnant:
            for m in self.species_set.species[sid].members:
                del self.population[m]
            self.species_set.remove(sid)
        if not self.species_set.species:
            log.warning("generation %d: every species stagnated; starting a new population",
                        self.generation)
            self.population = {}
            self._forget_dead()
            self._new_population()
            return
        self.tracker.new_generation()
        if c.strategy == "neat":
            self.population = canonical_reproduce(self.population, self.species_set, c, self.rng,
                                                  self.tracker, self._new_key)
            self.species_set.speciate(self.population, self.generation, c,
                                      keep_representatives=False)
            self.pending = {k: g for k, g in self.population.items() if g.fitness is None}
            self._forget_dead()
        else:
            new = eneat_breed(self.population, self.species_set, c, self.rng, self.tracker,
                              self._new_key)
            self.offspring.update(new)
            self.pending = dict(new)

    def _forget_dead(self) -> None:
        alive = set(self.population) | set(self.offspring)
        if self.champion is not None:
            alive.add(self.champion.key)
        self.records = {k: r for k, r in self.records.items() if k in alive}

    def _stats(self) -> GenerationStats:
        members = rank(list(self.population.values()))
        fitness = [g.fitness for g in members]
        best = members[0]
        candidates = members + list(self.offspring.values())
        gen_best = rank(candidates)[0]
        improved = self.champion is None or gen_best.fitness > self.champion.fitness
        if improved:
            self.champion = gen_best.copy()
        behaviours = [self.records[g.key].behaviour for g in members]
        div = (diversity(np.array(behaviours), self.config.diversity_k)
               if all(behaviours) and len({len(b) for b in behaviours}) == 1 else math.nan)
        species = tuple(
            SpeciesStats(sid, len(s.members), max(self.population[m].fitness for m in s.members))
            for sid, s in sorted(self.species_set.species.items()))
        return GenerationStats(
            generation=self.generation, evaluations=self.evaluations, best_fitness=best.fitness,
            mean_fitness=statistics.fmean(fitness),
            std_fitness=statistics.pstdev(fitness) if len(fitness) > 1 else 0.0,
            diversity=div, species=species, best_key=best.key,
            champion_key=self.champion.key, champion_fitness=self.champion.fitness,
            champion_improved=improved, failed_evaluations=self._failed)

    def champion_record(self) -> Record:
        return self.records[self.champion.key]

    # ----------------------------------------------------------------------- checkpointing
    def state_dict(self) -> dict:
        """Everything needed to continue bit-identically, as JSON-ready data."""
        def genomes(d: dict[int, Genome]) -> list[dict]:
            return [{"genome": d[k].to_dict(), "fitness": d[k].fitness} for k in sorted(d)]
        return {
            "format": STATE_FORMAT, "version": STATE_VERSION,
            "config": self.config.to_mapping(), "seed": self.seed,
            "rng": self.rng.bit_generator.state,
            "generation": self.generation, "evaluations": self.evaluations,
            "next_key": self.next_key, "ignored_results": self.ignored_results,
            "population": genomes(self.population), "offspring": genomes(self.offspring),
            "pending": sorted(self.pending),
            "records": [[k, list(r.behaviour), r.metrics, r.generation]
                        for k, r in sorted(self.records.items())],
            "champion": None if self.champion is None else
            {"genome": self.champion.to_dict(), "fitness": self.champion.fitness},
            "tracker": self.tracker.state_dict(),
            "species": self.species_set.state_dict(),
            "history": [s.to_dict() for s in self.history],
        }

    @classmethod
    def from_state(cls, state: dict) -> "Evolution":
        """Rebuild from `state_dict()` output. Raises ValueError on foreign or damaged data."""
        if not isinstance(state, dict) or state.get("format") != STATE_FORMAT:
            raise ValueError("not an eneat_ros evolution state")
        if state.get("version") != STATE_VERSION:
            raise ValueError(f"evolution state version {state.get('version')!r}; "
                             f"this eneat_ros reads version {STATE_VERSION}")
        try:
            return cls._from_checked_state(state)
        except (KeyError, TypeError, IndexError) as exc:
            raise ValueError(f"damaged evolution state: {type(exc).__name__}: {exc}") from exc

    @classmethod
    def _from_checked_state(cls, state: dict) -> "Evolution":
        evo = cls.__new__(cls)
        evo.config = NeatConfig.from_mapping(state["config"], "checkpoint.config")
        evo.seed = int(state["seed"])
        evo.rng = np.random.default_rng()
        evo.rng.bit_generator.state = state["rng"]
        evo.tracker = InnovationTracker(evo.config.num_inputs, evo.config.num_outputs)
        evo.tracker.load_state_dict(state["tracker"])
        evo.species_set = SpeciesSet()
        evo.species_set.load_state_dict(state["species"])
        evo.generation = int(state["generation"])
        evo.evaluations = int(state["evaluations"])
        evo.next_key = int(state["next_key"])
        evo.ignored_results = int(state["ignored_results"])

        def genomes(items: list[dict], where: str) -> dict[int, Genome]:
            out = {}
            for i, item in enumerate(items):
                g = Genome.from_dict(item["genome"], f"{where}[{i}]")
                g.fitness = None if item["fitness"] is None else float(item["fitness"])
                out[g.key] = g
            return out
        evo.population = genomes(state["population"], "checkpoint.population")
        evo.offspring = genomes(state["offspring"], "checkpoint.offspring")
        everything = {**evo.population, **evo.offspring}
        evo.pending = {int(k): everything[int(k)] for k in state["pending"]}
        evo.records = {int(k): Record(tuple(b), dict(m), int(g))
                       for k, b, m, g in state["records"]}
        champ = state["champion"]
        evo.champion = None
        if champ is not None:
            evo.champion = Genome.from_dict(champ["genome"], "checkpoint.champion")
            evo.champion.fitness = float(champ["fitness"])
        evo.history = [GenerationStats.from_dict(s) for s in state["history"]]
        evo._failed = 0
        return evo


def _replace_failed(evaluated: list[Genome], in_play: dict[int, Genome]) -> None:
    """A failed evaluation counts as the worst fitness among the genomes in play."""
    failed = [g for g in evaluated if g.fitness == -math.inf]
    if not failed:
        return
    finite = [g.fitness for g in in_play.values()
              if g.fitness is not None and math.isfinite(g.fitness)]
    worst = min(finite) if finite else 0.0
    for g in failed:
        g.fitness = worst
