"""The ask/tell seam: order independence, duplicates, unknown ids, failures, checkpoints."""
import json
import math

import numpy as np
import pytest

from eneat_ros.neat.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from eneat_ros.neat.config import NeatConfig
from eneat_ros.neat.evaluation import Evaluation
from eneat_ros.neat.evolution import Evolution, UnknownGenomeError


def config(strategy, **kw):
    return NeatConfig(strategy=strategy, num_inputs=3, num_outputs=2, population_size=30,
                      initial_connection_fraction=0.5, compatibility_threshold=1.5,
                      max_stagnation=4, **kw)


def fitness(genome):
    """A deterministic stand-in for a rollout: rewards weights near 1 and some structure."""
    enabled = [c.weight for c in genome.connections.values() if c.enabled]
    return float(sum(1.0 - (w - 1.0) ** 2 for w in enabled) + 0.1 * len(genome.hidden_ids()))


def evaluate(genomes):
    return [Evaluation(g.key, fitness(g), (fitness(g), len(g.connections) / 7.0),
                       {"steps": len(g.connections)}) for g in genomes]


def run(evo, order_seed=None, chunk=7, stop_after=None):
    """Drive evolution; with order_seed, results come back shuffled, in odd-sized chunks and
    with duplicates, as they would from many simulators."""
    rng = np.random.default_rng(order_seed)
    while not evo.done and (stop_after is None or len(evo.history) < stop_after):
        results = evaluate(evo.ask())
        if order_seed is not None:
            results = [results[i] for i in rng.permutation(len(results))]
            results += results[:3]                         # duplicates
        for i in range(0, len(results), chunk):
            evo.tell(results[i:i + chunk])
    return evo


def fingerprint(evo):
    """The whole state but the count of ignored duplicates."""
    return json.dumps({**evo.state_dict(), "ignored_results": None}, sort_keys=True)


@pytest.mark.parametrize("strategy", ["eneat", "neat"])
def test_told_order_and_grouping_do_not_matter(strategy):
    a = run(Evolution(config(strategy, max_generations=8), seed=5))
    b = run(Evolution(config(strategy, max_generations=8), seed=5), order_seed=1, chunk=4)
    c = run(Evolution(config(strategy, max_generations=8), seed=5), order_seed=2, chunk=13)
    assert fingerprint(a) == fingerprint(b) == fingerprint(c)
    assert b.ignored_results > 0
    assert a.history[-1].champion_fitness > a.history[0].best_fitness, "evolution improves"


def test_different_seeds_differ():
    a = run(Evolution(config("eneat", max_generations=3), seed=1))
    b = run(Evolution(config("eneat", max_generations=3), seed=2))
    assert fingerprint(a) != fingerprint(b)


def test_ask_returns_only_pending_genomes_with_unique_ids():
    evo = Evolution(config("eneat"), seed=0)
    first = evo.ask()
    assert len(first) == 30 and len({g.key for g in first}) == 30
    evo.tell(evaluate(first[:10]))
    assert [g.key for g in evo.ask()] == [g.key for g in first[10:]]
    stats = evo.tell(evaluate(first[10:]))
    assert len(stats) == 1 and stats[0].generation == 0 and stats[0].evaluations == 30
    offspring = evo.ask()
    assert len(offspring) == 30                                  # lambda = mu
    assert not {g.key for g in offspring} & {g.key for g in first}


def test_unknown_ids_are_rejected_and_nothing_is_applied():
    evo = Evolution(config("eneat"), seed=0)
    batch = evaluate(evo.ask())
    with pytest.raises(UnknownGenomeError, match="10000"):
        evo.tell(batch[:5] + [Evaluation(10000, 1.0)])
    assert len(evo.ask()) == 30 and evo.evaluations == 0


def test_late_duplicates_from_an_earlier_generation_are_ignored():
    evo = Evolution(config("neat"), seed=0)
    first = evaluate(evo.ask())
    evo.tell(first)
    evo.tell(first[:5])
    assert evo.ignored_results == 5 and evo.generation == 1


def test_non_finite_and_failed_results_count_as_the_worst(caplog):
    evo = Evolution(config("eneat"), seed=0)
    batch = evaluate(evo.ask())
    batch[0] = Evaluation(batch[0].key, math.nan)
    batch[1] = Evaluation(batch[1].key, 0.0, error="compile error: cycle")
    batch[2] = Evaluation(batch[2].key, math.inf)
    (stats,) = evo.tell(batch)
    worst = min(r.fitness for r in batch[3:])
    for key in (batch[0].key, batch[1].key, batch[2].key):
        assert evo.population[key].fitness == worst
    assert stats.failed_evaluations == 3 and math.isfinite(stats.mean_fitness)
    assert "compile error: cycle" in caplog.text


def test_stats_report_species_diversity_and_the_champion():
    evo = run(Evolution(config("eneat", max_generations=5), seed=3))
    for s in evo.history:
        assert sum(sp.size for sp in s.species) == 30
        assert s.best_fitness >= s.mean_fitness and s.std_fitness >= 0
        assert s.diversity > 0
    champs = [s.champion_fitness for s in evo.history]
    assert champs == sorted(champs)
    assert evo.champion.fitness == champs[-1]
    assert evo.champion_record().metrics["steps"] == len(evo.champion.connections)


def test_eneat_best_never_drops_and_population_stays_mu():
    evo = run(Evolution(config("eneat", max_generations=12), seed=4))
    best = [s.best_fitness for s in evo.history]
    assert best == sorted(best), "elitist: the population's best never gets worse"
    assert all(sum(sp.size for sp in s.species) == 30 for s in evo.history)
    # Each generation after the first costs exactly lambda = mu evaluations.
    assert [s.evaluations for s in evo.history] == [30 * (g + 1) for g in range(12)]


def test_canonical_neat_keeps_each_species_best_and_replaces_the_rest():
    evo = Evolution(config("neat", elitism=1), seed=4)
    first = {g.key: g for g in evo.ask()}
    results = evaluate(first.values())
    score = {r.key: r.fitness for r in results}
    old_species = [list(s.members) for s in evo.species_set.species.values()]
    evo.tell(results)
    elites = {max(members, key=lambda k: (score[k], -k)) for members in old_species}
    assert set(evo.population) & set(first) == elites
    assert all(evo.population[k].fitness == score[k] for k in elites)   # not re-evaluated
    assert {g.key for g in evo.ask()} == set(evo.population) - elites


@pytest.mark.parametrize("strategy", ["eneat", "neat"])
def test_resume_from_checkpoint_is_bit_identical(tmp_path, strategy):
    straight = run(Evolution(config(strategy, max_generations=6), seed=9))
    first = run(Evolution(config(strategy, max_generations=6), seed=9), stop_after=3)
    save_checkpoint(first, tmp_path / "checkpoint.json")
    resumed = run(load_checkpoint(tmp_path / "checkpoint.json"))
    assert [s.to_dict() for s in resumed.history] == [s.to_dict() for s in straight.history]
    assert resumed.champion == straight.champion
    assert fingerprint(resumed) == fingerprint(straight)


def test_offspring_buffer_keeps_mu():
    evo = run(Evolution(config("eneat", max_generations=7, offspring_buffer_generations=3),
                        seed=2))
    assert len(evo.population) == 30
    assert evo.history[-1].evaluations == 30 * 7


def test_damaged_checkpoints_are_refused(tmp_path):
    evo = run(Evolution(config("eneat", max_generations=2), seed=1))
    good = tmp_path / "c.json"
    save_checkpoint(evo, good)
    text = good.read_text()
    cases = {
        "truncated.json": text[: len(text) // 2],
        "foreign.json": json.dumps({"hello": "world"}),
        "version.json": text.replace('"version":1', '"version":99', 1),
        "badgenome.json": text.replace('"activation":["sigmoid"', '"activation":["nope"', 1),
        "missing.json": json.dumps({**json.loads(text), "population": None}),
    }
    for name, content in cases.items():
        (tmp_path / name).write_text(content)
        with pytest.raises(CheckpointError, match=name):
            load_checkpoint(tmp_path / name)
    with pytest.raises(CheckpointError, match="cannot read"):
        load_checkpoint(tmp_path / "absent.json")


def test_a_finished_run_extended_continues_as_if_never_stopped(tmp_path):
    straight = run(Evolution(config("eneat", max_generations=6), seed=9))
    short = run(Evolution(config("eneat", max_generations=3), seed=9))
    assert short.done and short.ask() == []
    save_checkpoint(short, tmp_path / "c.json")
    resumed = load_checkpoint(tmp_path / "c.json")
    resumed.extend(config("eneat", max_generations=6))
    assert len(resumed.ask()) == 30
    assert fingerprint(run(resumed)) == fingerprint(straight)
