"""The two reproduction strategies behind one switch.

- `canonical_reproduce`: neat-python's DefaultReproduction, a (mu, lambda) scheme: per-species
  elitism, truncation to `survival_threshold`, parents drawn at random from the survivors, and
  the new generation replaces the old.
- eNEAT, the paper's (mu + lambda) scheme (Algorithm 1), in two halves around the evaluation of
  the offspring: `eneat_breed` makes lambda offspring by e%-tournament selection within each
  species, crossover and mutation; `eneat_select` keeps the best T% of every species of the
  re-speciated parents+offspring pool and brings the population back to mu.

Both share the neat-python mechanics of how many offspring a species gets: its adjusted
(shared) fitness, smoothed against its current size.
"""
from __future__ import annotations

import math
import statistics
from typing import Callable

import numpy as np

from .config import NeatConfig
from .crossover import crossover
from .genome import Genome
from .innovation import InnovationTracker
from .mutation import mutate_attributes, mutate_structure
from .species import SpeciesSet


def _rank_key(genome: Genome) -> tuple[float, int]:
    return -genome.fitness, genome.key


def rank(genomes: list[Genome]) -> list[Genome]:
    """Best first; ties broken by the lower key, so selection never depends on order."""
    return sorted(genomes, key=_rank_key)


def compute_spawn(adjusted_fitness: list[float], previous_sizes: list[int], total: int,
                  min_species_size: int) -> list[int]:
    """neat-python's DefaultReproduction.compute_spawn: each species moves half-way from its
    current size towards its fitness-proportional share of `total`, then all are normalised."""
    af_sum = sum(adjusted_fitness)
    spawn_amounts = []
    for af, ps in zip(adjusted_fitness, previous_sizes):
        s = max(min_species_size, af / af_sum * total) if af_sum > 0 else min_species_size
        d = (s - ps) * 0.5
        c = int(round(d))
        spawn = ps
        if abs(c) > 0:
            spawn += c
        elif d > 0:
            spawn += 1
        elif d < 0:
            spawn -= 1
        spawn_amounts.append(spawn)
    total_spawn = sum(spawn_amounts)
    norm = total / total_spawn if total_spawn else 0.0   # all zero: the exact pass shares out
    return adjust_spawn_exact([max(min_species_size, int(round(n * norm)))
                               for n in spawn_amounts], total, min_species_size)


def adjust_spawn_exact(spawn: list[int], total: int, min_species_size: int) -> list[int]:
    """neat-python 2.x: make the counts sum to `total` exactly, one at a time round-robin,
    adding to the smallest species first or taking from the largest first, never below the
    minimum (if the minima alone exceed `total`, the minima win)."""
    spawn = list(spawn)
    diff = total - sum(spawn)
    order = sorted(range(len(spawn)), key=lambda i: spawn[i], reverse=diff < 0)
    i = 0
    stuck = 0
    while diff and stuck < len(order):
        idx = order[i]
        if diff > 0:
            spawn[idx] += 1
            diff -= 1
            stuck = 0
        elif spawn[idx] > min_species_size:
            spawn[idx] -= 1
            diff += 1
            stuck = 0
        else:
            stuck += 1
        i = (i + 1) % len(order)
    return spawn


def species_spawn(species_set: SpeciesSet, population: dict[int, Genome], total: int,
                  min_species_size: int) -> dict[int, int]:
    """Offspring per species from adjusted fitness: the mean member fitness, shifted and scaled
    by the population's fitness range (neat-python's fitness sharing)."""
    sids = sorted(species_set.species)
    fitnesses = [population[m].fitness for sid in sids for m in species_set.species[sid].members]
    lo, hi = min(fitnesses), max(fitnesses)
    span = max(1.0, hi - lo)
    adjusted = []
    for sid in sids:
        s = species_set.species[sid]
        s.adjusted_fitness = (statistics.fmean(population[m].fitness for m in s.members) - lo) / span
        adjusted.append(s.adjusted_fitness)
    sizes = [len(species_set.species[sid].members) for sid in sids]
    return dict(zip(sids, compute_spawn(adjusted, sizes, total, min_species_size)))


def _child(parent_a: Genome, parent_b: Genome, key: int, rng: np.random.Generator,
           config: NeatConfig, tracker: InnovationTracker) -> Genome:
    """A child with its structural mutations; its attributes are mutated with its brood's."""
    child = crossover(parent_a, parent_b, key, rng)
    mutate_structure(child, rng, config, tracker)
    return child


def canonical_reproduce(population: dict[int, Genome], species_set: SpeciesSet,
                        config: NeatConfig, rng: np.random.Generator,
                        tracker: InnovationTracker, new_key: Callable[[], int]) -> dict[int, Genome]:
    """The next generation: elites (unchanged, fitness kept) and children (to be evaluated)."""
    min_size = max(config.min_species_size, config.elitism)
    spawn = species_spawn(species_set, population, config.population_size, min_size)
    new_population: dict[int, Genome] = {}
    children: list[Genome] = []
    for sid, count in spawn.items():
        members = rank([population[m] for m in species_set.species[sid].members])
        count = max(count, config.elitism)
        for elite in members[:config.elitism]:
            new_population[elite.key] = elite
            count -= 1
        if count <= 0:
            continue
        cutoff = max(2, int(math.ceil(config.survival_threshold * len(members))))
        parents = members[:cutoff]
        for _ in range(count):
            a = parents[int(rng.integers(len(parents)))]
            b = parents[int(rng.integers(len(parents)))]
            child = _child(a, b, new_key(), rng, config, tracker)
            new_population[child.key] = child
            children.append(child)
    mutate_attributes(children, rng, config)
    return new_population


def tournament(members: list[Genome], size: int, rng: np.random.Generator) -> Genome:
    """`size` distinct members drawn at random; the fittest of them wins."""
    entrants = rng.choice(len(members), size=min(size, len(members)), replace=False)
    return min((members[i] for i in entrants.tolist()), key=_rank_key)


def tournament_size(species_size: int, config: NeatConfig) -> int:
    """e% of the species, at least `tournament_min_size` (the paper: 10%, at least 2)."""
    return max(config.tournament_min_size, round(config.tournament_fraction * species_size))


def eneat_breed(population: dict[int, Genome], species_set: SpeciesSet, config: NeatConfig,
                rng: np.random.Generator, tracker: InnovationTracker,
                new_key: Callable[[], int]) -> dict[int, Genome]:
    """Exactly lambda offspring, shared out among species by adjusted fitness (a weak species
    may get none this generation; its members still compete in selection), each from two
    parents picked by tournament within the species."""
    spawn = species_spawn(species_set, population, config.offspring_size, 0)
    offspring: dict[int, Genome] = {}
    for sid, count in spawn.items():
        members = [population[m] for m in species_set.species[sid].members]
        size = tournament_size(len(members), config)
        for _ in range(count):
            a = tournament(members, size, rng)
            b = tournament(members, size, rng)
            child = _child(a, b, new_key(), rng, config, tracker)
            offspring[child.key] = child
    mutate_attributes(list(offspring.values()), rng, config)
    return offspring


def eneat_select(pool: dict[int, Genome], species_set: SpeciesSet, mu: int, fraction: float,
                 rng: np.random.Generator) -> dict[int, Genome]:
    """Keep the best `fraction` (T%, rounded up) of every species of the speciated pool, then
    bring the total to exactly mu: drop the worst survivors that are not their species' best, or
    take back the best of the dropped. A random survivor then represents each species."""
    kept: list[Genome] = []
    dropped: list[Genome] = []
    species_best: set[int] = set()
    for sid in sorted(species_set.species):
        members = rank([pool[m] for m in species_set.species[sid].members])
        n_keep = math.ceil(fraction * len(members))
        kept += members[:n_keep]
        dropped += members[n_keep:]
        species_best.add(members[0].key)
    if len(kept) > mu:
        removable = [g for g in rank(kept) if g.key not in species_best]
        excess = {g.key for g in removable[max(0, len(removable) - (len(kept) - mu)):]}
        kept = rank([g for g in kept if g.key not in excess])[:mu]
    elif len(kept) < mu:
        kept += rank(dropped)[:mu - len(kept)]
    survivors = {g.key: g for g in kept}
    for sid in sorted(species_set.species):
        s = species_set.species[sid]
        s.members = [m for m in s.members if m in survivors]
        if not s.members:
            species_set.remove(sid)
    species_set.choose_random_representatives(survivors, rng)
    return survivors
