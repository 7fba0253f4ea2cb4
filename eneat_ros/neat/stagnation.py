"""Stagnation: species that stopped improving are removed (neat-python's DefaultStagnation).

A species' fitness is the best (or mean) fitness of its members. A species that has not
improved on its best-ever fitness for `max_stagnation` (the paper's Th_s) generations is
stagnant and is removed, except that the `species_elitism` species with the highest fitness
are always kept: the paper's minimum number of species.
"""
from __future__ import annotations

import statistics

from .config import NeatConfig
from .genome import Genome
from .species import SpeciesSet


def update_stagnation(species_set: SpeciesSet, population: dict[int, Genome], generation: int,
                      config: NeatConfig) -> list[int]:
    """Record this generation's species fitness and return the keys of the stagnant species
    (not yet removed), in ascending key order."""
    aggregate = max if config.species_fitness_func == "max" else statistics.fmean
    ranked = []
    for sid in sorted(species_set.species):
        s = species_set.species[sid]
        prev_best = max(s.fitness_history) if s.fitness_history else None
        s.fitness = aggregate([population[m].fitness for m in s.members])
        s.fitness_history.append(s.fitness)
        if prev_best is None or s.fitness > prev_best:
            s.last_improved = generation
        ranked.append(s)
    # Ascending fitness (ties: higher key first), so the last `species_elitism` are the best.
    ranked.sort(key=lambda s: (s.fitness, -s.key))
    stagnant = []
    non_stagnant = len(ranked)
    for index, s in enumerate(ranked):
        protected = len(ranked) - index <= config.species_elitism
        if (not protected and non_stagnant > config.species_elitism
                and generation - s.last_improved >= config.max_stagnation):
            stagnant.append(s.key)
            non_stagnant -= 1
    return sorted(stagnant)
