"""Speciation (nearest representative within the threshold) and stagnation."""

from eneat_ros.neat.config import NeatConfig
from eneat_ros.neat.species import Species, SpeciesSet
from eneat_ros.neat.stagnation import update_stagnation
from genome_factory import make_genome

CFG = NeatConfig(num_inputs=2, num_outputs=1, compatibility_threshold=1.0,
                 compatibility_weight_coefficient=1.0, compatibility_disjoint_coefficient=1.0)


def population(weights):
    return {k: make_genome(k, [(0, -1, 0, w)], fitness=float(k)) for k, w in enumerate(weights)}


def test_genomes_join_the_nearest_representative_within_the_threshold():
    # Distance between single-connection genomes = |w1 - w2| / 1 (nodes identical).
    pop = population([0.0, 0.3, 5.0, 5.8, 0.9, 2.0])
    ss = SpeciesSet()
    ss.speciate(pop, 0, CFG, keep_representatives=False)
    groups = sorted(sorted(s.members) for s in ss.species.values())
    # 0 founds; 1 (0.3) and 4 (0.9) join it; 2 founds; 3 (0.8 from 2) joins; 5 is 2.0 from 0
    # and 3.0 from 2: founds a third.
    assert groups == [[0, 1, 4], [2, 3], [5]]


def test_keep_representatives_assigns_to_the_nearest_of_several():
    pop = population([0.0, 1.4, 0.6, 0.8])
    ss = SpeciesSet()
    ss.species = {1: Species(1, 0, 0), 2: Species(2, 0, 1)}
    ss.representatives = {0: pop[0], 1: pop[1]}
    ss.speciate(pop, 1, CFG, keep_representatives=True)
    assert ss.species[1].members == [0, 2] and ss.species[2].members == [1, 3]
    assert ss.species[1].representative == 0


def test_canonical_takes_the_closest_new_genome_as_representative():
    old = population([0.0])
    ss = SpeciesSet()
    ss.speciate(old, 0, CFG, keep_representatives=False)
    new = {k: make_genome(k, [(0, -1, 0, w)]) for k, w in [(10, 0.5), (11, 0.1), (12, 3.0)]}
    ss.speciate(new, 1, CFG, keep_representatives=False)
    (sid_a, a), (sid_b, b) = sorted(ss.species.items())
    assert a.representative == 11 and a.members == [10, 11] and b.members == [12]


def make_species_set(fitness_by_species):
    pop, ss, key = {}, SpeciesSet(), 0
    for sid, fits in fitness_by_species.items():
        members = []
        for f in fits:
            pop[key] = make_genome(key, [(0, -1, 0, 0.0)], fitness=f)
            members.append(key)
            key += 1
        ss.species[sid] = Species(sid, 0, members[0], members, last_improved=0)
    return pop, ss


def test_stagnant_species_are_removed_but_the_best_species_elitism_are_kept():
    cfg = NeatConfig(max_stagnation=3, species_elitism=2)
    pop, ss = make_species_set({1: [1.0], 2: [5.0], 3: [3.0], 4: [2.0]})
    for gen in range(3):
        assert update_stagnation(ss, pop, gen, cfg) == []
    pop[0].fitness = 1.5                       # species 1 improves at generation 3
    stagnant = update_stagnation(ss, pop, 3, cfg)
    # 2 and 3 are the two fittest: protected; 4 has not improved since generation 0.
    assert stagnant == [4]
    assert ss.species[1].last_improved == 3


def test_minimum_number_of_species_survives_total_stagnation():
    cfg = NeatConfig(max_stagnation=1, species_elitism=3)
    pop, ss = make_species_set({1: [1.0], 2: [2.0], 3: [3.0], 4: [4.0], 5: [0.5]})
    update_stagnation(ss, pop, 0, cfg)
    assert update_stagnation(ss, pop, 5, cfg) == [1, 5]      # 3 remain: 2, 3, 4


def test_mean_species_fitness():
    cfg = NeatConfig(species_fitness_func="mean")
    pop, ss = make_species_set({1: [1.0, 3.0]})
    update_stagnation(ss, pop, 0, cfg)
    assert ss.species[1].fitness == 2.0
