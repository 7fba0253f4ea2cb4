"""Species: a representative, members, and the fitness history stagnation reads.

Two ways to speciate a population, one per strategy:
- canonical (neat-python's DefaultSpeciesSet): each existing species first takes as its new
  representative the genome closest to its old one, then every other genome joins the species
  of its nearest representative if that is within the threshold, else founds a new species;
- eNEAT (the paper): the representatives are members of the pool being speciated (a random
  survivor of each species), so they stay; every other genome joins the nearest as above.
Genomes are visited in ascending key order, so the outcome never depends on arrival order.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .config import NeatConfig
from .distance import DistanceTable
from .genome import Genome


@dataclass
class Species:
    key: int
    created: int
    representative: int                       # genome key
    members: list[int] = field(default_factory=list)
    last_improved: int = 0
    fitness: float | None = None              # species fitness as stagnation last saw it
    fitness_history: list[float] = field(default_factory=list)
    adjusted_fitness: float | None = None

    def state_dict(self) -> dict:
        return {"key": self.key, "created": self.created, "representative": self.representative,
                "members": self.members, "last_improved": self.last_improved,
                "fitness": self.fitness, "fitness_history": self.fitness_history}

    @classmethod
    def from_state(cls, s: dict) -> "Species":
        return cls(int(s["key"]), int(s["created"]), int(s["representative"]),
                   [int(m) for m in s["members"]], int(s["last_improved"]), s["fitness"],
                   [float(f) for f in s["fitness_history"]])


class SpeciesSet:
    def __init__(self) -> None:
        self.species: dict[int, Species] = {}
        # genome key -> genome; kept after the genome leaves the population (canonical NEAT),
        # shared, not copied: a genome never changes once it has been evaluated.
        self.representatives: dict[int, Genome] = {}
        self.next_key = 1
        self._genes: dict = {}     # genome key -> distance.gene_arrays, reused across calls

    def species_of(self) -> dict[int, int]:
        """genome key -> species key."""
        return {m: s.key for s in self.species.values() for m in s.members}

    def speciate(self, population: dict[int, Genome], generation: int, config: NeatConfig,
                 keep_representatives: bool) -> None:
        """Partition `population` into species (see the module docstring for the two modes)."""
        keys = sorted(population)
        n = len(keys)
        # Old representatives that left the pool still take part, as extra rows of the table.
        gone = [g for k, g in sorted(self.representatives.items()) if k not in population]
        table = DistanceTable([population[k] for k in keys] + gone, config, self._genes)
        self._genes = {k: self._genes[k] for k in table.keys}
        unassigned = np.zeros(len(table.keys), bool)
        unassigned[:n] = True
        reps: dict[int, int] = {}                 # species key -> representative row
        for sid in sorted(self.species):
            old_row = table.row[self.species[sid].representative]
            if keep_representatives:
                row = old_row if old_row < n else None
            else:
                candidates = np.flatnonzero(unassigned)
                row = (int(candidates[np.argmin(table.from_row(old_row)[candidates])])
                       if len(candidates) else None)
            if row is not None:
                reps[sid] = row
                unassigned[row] = False
        rep_dist = {sid: table.from_row(row) for sid, row in reps.items()}
        members: dict[int, list[int]] = {sid: [keys[row]] for sid, row in reps.items()}
        for row in np.flatnonzero(unassigned):
            best_sid, best_d = None, config.compatibility_threshold
            for sid, dists in rep_dist.items():
                if dists[row] < best_d:
                    best_sid, best_d = sid, dists[row]
            if best_sid is None:
                best_sid = self.next_key
                self.next_key += 1
                rep_dist[best_sid] = table.from_row(row)
                reps[best_sid] = row
                members[best_sid] = []
            members[best_sid].append(keys[row])
        new_species = {}
        for sid, row in reps.items():
            s = self.species.get(sid) or Species(sid, generation, keys[row],
                                                 last_improved=generation)
            s.representative = keys[row]
            s.members = sorted(members[sid])
            new_species[sid] = s
        self.species = new_species
        self.representatives = {keys[row]: population[keys[row]] for row in reps.values()}

    def choose_random_representatives(self, population: dict[int, Genome],
                                      rng: np.random.Generator) -> None:
        """eNEAT: a random member of each species becomes its representative."""
        for sid in sorted(self.species):
            s = self.species[sid]
            s.representative = s.members[int(rng.integers(len(s.members)))]
        self.representatives = {s.representative: population[s.representative]
                                for s in self.species.values()}

    def remove(self, sid: int) -> None:
        rep = self.species.pop(sid).representative
        self.representatives.pop(rep, None)

    # ----------------------------------------------------------------------- checkpointing
    def state_dict(self) -> dict:
        return {"next_key": self.next_key,
                "species": [self.species[k].state_dict() for k in sorted(self.species)],
                "representatives": [self.representatives[k].to_dict()
                                    for k in sorted(self.representatives)]}

    def load_state_dict(self, state: dict) -> None:
        self.next_key = int(state["next_key"])
        self.species = {int(s["key"]): Species.from_state(s) for s in state["species"]}
        self.representatives = {g["key"]: Genome.from_dict(g, "checkpoint.representative")
                                for g in state["representatives"]}
