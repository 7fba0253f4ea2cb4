"""eNEAT and canonical reproduction semantics on hand-made fitness values."""

import numpy as np

from eneat_ros.neat.config import NeatConfig
from eneat_ros.neat.innovation import InnovationTracker
from eneat_ros.neat.reproduction import (canonical_reproduce, compute_spawn, eneat_breed,
                                         eneat_select, tournament, tournament_size)
from eneat_ros.neat.species import Species, SpeciesSet
from genome_factory import make_genome


def species_set_of(groups, pool):
    ss = SpeciesSet()
    for sid, members in groups.items():
        ss.species[sid] = Species(sid, 0, members[0], sorted(members))
        ss.representatives[members[0]] = pool[members[0]]
    return ss


def pool_of(fitness):
    return {k: make_genome(k, [(0, -1, 0, 0.1)], fitness=f) for k, f in fitness.items()}


def test_tournament_picks_the_fittest_entrant():
    members = [make_genome(k, fitness=f) for k, f in enumerate([3.0, 9.0, 1.0, 7.0, 5.0])]
    for seed in range(50):
        rng = np.random.default_rng(seed)
        state = rng.bit_generator.state
        winner = tournament(members, 2, rng)
        rng.bit_generator.state = state
        entrants = rng.choice(5, size=2, replace=False)
        assert winner.fitness == max(members[i].fitness for i in entrants)
    assert tournament(members, 5, np.random.default_rng(0)).fitness == 9.0


def test_tournament_size_is_e_percent_at_least_two():
    cfg = NeatConfig(tournament_fraction=0.1, tournament_min_size=2)
    assert [tournament_size(n, cfg) for n in (1, 10, 30, 55, 200)] == [2, 2, 3, 6, 20]


def test_exactly_the_best_half_of_every_species_survives():
    fitness = {0: 5.0, 1: 1.0, 2: 3.0, 3: 4.0, 10: 9.0, 11: 2.0, 12: 8.0, 13: 0.0}
    pool = pool_of(fitness)
    ss = species_set_of({1: [0, 1, 2, 3], 2: [10, 11, 12, 13]}, pool)
    survivors = eneat_select(pool, ss, mu=4, fraction=0.5, rng=np.random.default_rng(0))
    assert sorted(survivors) == [0, 3, 10, 12]
    assert ss.species[1].members == [0, 3] and ss.species[2].members == [10, 12]
    assert ss.species[1].representative in (0, 3) and ss.species[2].representative in (10, 12)


def test_a_parent_better_than_all_its_offspring_survives():
    # Parents 0..3 (population), offspring 4..7: parent 0 beats every offspring.
    fitness = {0: 10.0, 1: 0.5, 2: 0.4, 3: 0.3, 4: 2.0, 5: 3.0, 6: 4.0, 7: 5.0}
    pool = pool_of(fitness)
    ss = species_set_of({1: list(fitness)}, pool)
    survivors = eneat_select(pool, ss, mu=4, fraction=0.5, rng=np.random.default_rng(0))
    assert sorted(survivors) == [0, 5, 6, 7]


def test_population_is_brought_back_to_mu():
    # Three odd-sized species: ceil(T * n) keeps 2 + 2 + 1 = 5 > mu = 4, so the worst survivor
    # that is not its species' best goes; a species' best is never dropped.
    fitness = {0: 1.0, 1: 2.0, 2: 3.0, 10: 7.0, 11: 8.0, 12: 9.0, 20: 0.1}
    pool = pool_of(fitness)
    ss = species_set_of({1: [0, 1, 2], 2: [10, 11, 12], 3: [20]}, pool)
    survivors = eneat_select(pool, ss, mu=4, fraction=0.5, rng=np.random.default_rng(0))
    assert sorted(survivors) == [2, 11, 12, 20]
    # Too few: the best of the dropped come back.
    pool = pool_of(fitness)
    ss = species_set_of({1: [0, 1, 2], 2: [10, 11, 12], 3: [20]}, pool)
    survivors = eneat_select(pool, ss, mu=6, fraction=0.5, rng=np.random.default_rng(0))
    assert sorted(survivors) == [1, 2, 10, 11, 12, 20]


def test_eneat_breeds_lambda_offspring_from_tournament_winners():
    cfg = NeatConfig(num_inputs=2, num_outputs=1, population_size=10, min_species_size=1,
                     tournament_fraction=0.1, tournament_min_size=10, node_add_prob=0.0,
                     conn_add_prob=0.0, node_delete_prob=0.0, conn_delete_prob=0.0,
                     weight_mutate_rate=0.0, weight_replace_rate=0.0, bias_mutate_rate=0.0,
                     bias_replace_rate=0.0, enabled_mutate_rate=0.0)
    # A tournament of the whole species always picks the best, so every child is its copy.
    pop = {k: make_genome(k, [(0, -1, 0, float(k))], fitness=float(k)) for k in range(10)}
    ss = species_set_of({1: list(range(10))}, pop)
    keys = iter(range(100, 200))
    kids = eneat_breed(pop, ss, cfg, np.random.default_rng(0), InnovationTracker(2, 1),
                       lambda: next(keys))
    assert len(kids) == 10 and min(kids) == 100
    assert {c.connections[0].weight for c in kids.values()} == {9.0}
    assert all(c.fitness is None for c in kids.values())


def test_canonical_keeps_elites_and_replaces_the_rest():
    cfg = NeatConfig(num_inputs=2, num_outputs=1, population_size=8, elitism=2,
                     survival_threshold=0.25, min_species_size=2)
    pop = {k: make_genome(k, [(0, -1, 0, float(k))], fitness=float(k)) for k in range(8)}
    ss = species_set_of({1: list(range(8))}, pop)
    keys = iter(range(100, 200))
    new = canonical_reproduce(pop, ss, cfg, np.random.default_rng(0), InnovationTracker(2, 1),
                              lambda: next(keys))
    assert len(new) == 8
    assert new[7] is pop[7] and new[6] is pop[6]                  # elites, fitness kept
    children = [g for k, g in new.items() if k >= 100]
    assert len(children) == 6 and all(g.fitness is None for g in children)
    assert all(k not in new for k in range(6))                     # the rest replaced


def test_spawn_counts_match_neat_python():
    """Offspring allocation is neat-python 2.x's compute_spawn + _adjust_spawn_exact."""
    from neat.reproduction import DefaultReproduction
    rng = np.random.default_rng(0)
    compared = 0
    for _ in range(500):
        n = int(rng.integers(1, 8))
        af = list(rng.random(n) * (rng.random() < 0.9))
        sizes = [int(s) for s in rng.integers(1, 60, n)]
        total, minimum = int(rng.integers(2 * n, 300)), int(rng.integers(1, 3))
        expected = DefaultReproduction.compute_spawn(af, sizes, total, minimum)
        try:
            expected = DefaultReproduction._adjust_spawn_exact(None, expected, total, minimum)
        except RuntimeError:
            continue               # neat-python gives up on a few infeasible corner cases
        assert compute_spawn(af, sizes, total, minimum) == expected
        compared += 1
    assert compared > 400
    # Half-way moves give 26 + 50 + 75 = 151; the exact adjustment takes one from the largest.
    assert compute_spawn([0.0, 0.5, 1.0], [50, 50, 50], 150, 2) == [26, 50, 74]
