"""The batched evaluator against the reference gymnasium loop, bit for bit: fitness,
behaviour, gym return, distance and steps, on random, evolved-like and broken genomes."""
import json
import math
import struct
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from eneat_ros.neat.config import ConfigError
from eneat_ros.neat.genome import ConnectionGene, Genome, NodeGene
from eneat_ros.sim.batch import BatchEvaluator, Feed, evaluate_batch
from eneat_ros.sim.config import EpisodeConfig
from eneat_ros.sim.rollout import make_env, rollout_gymnasium
from eneat_ros.sim.seeds import episode_seed
from genomes import initial_genome, random_genome

WALKERS = [Genome.from_dict(d) for d in
           json.loads((Path(__file__).parent / "data" / "walkers.json").read_text())]


def bits(x: float) -> bytes:
    return struct.pack("<d", x)


def assert_same(got, want):
    """Equal to the last bit (and -0.0 is not 0.0)."""
    assert (got.key, got.error) == (want.key, want.error)
    assert bits(got.fitness) == bits(want.fitness), (got, want)
    assert [bits(b) for b in got.behaviour] == [bits(b) for b in want.behaviour], (got, want)
    assert sorted(got.metrics) == sorted(want.metrics)
    for name in want.metrics:
        assert bits(got.metrics[name]) == bits(want.metrics[name]), (name, got, want)


def reference(jobs, episode):
    env = make_env(episode)
    try:
        return [rollout_gymnasium(g, seed, episode, env) for g, seed in jobs]
    finally:
        env.close()


def jobs_of(genomes, run_seed=11):
    return [(g, episode_seed(run_seed, g.key)) for g in genomes]


def with_keys(genomes, start):
    out = []
    for i, g in enumerate(genomes):
        out.append(g.copy(start + i))
    return out


# ---------------------------------------------------------------------------- bit-exact
def test_short_terminating_episodes_many_genomes():
    """Early evolution: episodes end on a fall after a few dozen steps and slots are
    refilled almost every step; plus the evolved-like genomes, which last much longer."""
    rng = np.random.default_rng(5)
    genomes = [initial_genome(rng, k) for k in range(150)]
    genomes += [random_genome(rng, k, weight_scale=2.0) for k in range(150, 210)]
    genomes += with_keys(WALKERS, 210)
    order = rng.permutation(len(genomes))
    jobs = jobs_of([genomes[i] for i in order])
    episode = EpisodeConfig()
    want = reference(jobs, episode)
    assert max(e.metrics["steps"] for e in want) > 500
    for slots, threads in ((16, 2), (5, 1)):
        got = evaluate_batch(jobs, episode, slots=slots, threads=threads)
        for g, w in zip(got, want):
            assert_same(g, w)


def test_full_length_episodes():
    """5000 steps without termination: the chaotic regime where one ulp would show."""
    rng = np.random.default_rng(6)
    genomes = [initial_genome(rng, k) for k in range(6)] + with_keys(WALKERS, 6)
    jobs = jobs_of(genomes)
    episode = EpisodeConfig(terminate_when_unhealthy=False, reward="distance")
    want = reference(jobs, episode)
    assert all(e.metrics["steps"] == 5000 for e in want)
    assert max(e.behaviour[0] for e in want) > 0.0
    for g, w in zip(evaluate_batch(jobs, episode, slots=4, threads=2), want):
        assert_same(g, w)


def test_fitness_is_the_configured_reward():
    rng = np.random.default_rng(7)
    jobs = jobs_of([initial_genome(rng, k) for k in range(4)] + with_keys(WALKERS[:2], 4))
    with BatchEvaluator(EpisodeConfig(max_steps=300), slots=3) as ev:
        base = ev.evaluate(jobs)
    for reward, pick in (("distance", lambda e: e.metrics["distance"]),
                         ("gym", lambda e: e.metrics["gym_return"]),
                         ("independent_leg", lambda e: e.behaviour[0])):
        episode = EpisodeConfig(max_steps=300, reward=reward)
        for e, b in zip(evaluate_batch(jobs, episode, slots=3), base):
            assert bits(e.fitness) == bits(pick(b))
            assert e.metrics == b.metrics and e.behaviour == b.behaviour


# ---------------------------------------------------------------------------- bad input
def broken_genomes(rng):
    """(genome, what the error says): each must fail alone."""
    wrong_inputs = initial_genome(rng, 1000, num_inputs=16)
    wrong_outputs = initial_genome(rng, 1001, num_outputs=5)
    cycle = random_genome(rng, 1002, hidden=3)
    h = sorted(cycle.hidden_ids())
    cycle.connections[10 ** 6] = ConnectionGene(10 ** 6, h[0], h[1], 1.0, True)
    cycle.connections[10 ** 6 + 1] = ConnectionGene(10 ** 6 + 1, h[1], h[0], 1.0, True)
    nan_weight = initial_genome(rng, 1003)
    next(iter(nan_weight.connections.values())).weight = math.nan
    unknown = initial_genome(rng, 1004)
    unknown.connections[999] = ConnectionGene(999, 77, 0, 1.0, True)
    # five cubes in a row: (1e3 * z)^(3^5) overflows a float within the first step
    cubes = Genome(1005, 17, 6, {i: NodeGene(i, 0.0, 1.0, "cube" if i in (0, 6, 7, 8, 9)
                                             else "clamped", "sum") for i in range(10)},
                   {1: ConnectionGene(1, -1, 6, 1e3, True), 2: ConnectionGene(2, 6, 7, 1.0, True),
                    3: ConnectionGene(3, 7, 8, 1.0, True), 4: ConnectionGene(4, 8, 9, 1.0, True),
                    5: ConnectionGene(5, 9, 0, 1.0, True)})
    return [(wrong_inputs, "has 16 inputs, expected 17"),
            (wrong_outputs, "has 5 outputs, expected 6"),
            (cycle, "cycle"), (nan_weight, "non-finite weight"),
            (unknown, "unknown node 77"), (cubes, "network overflow at step 0")]


def test_a_broken_genome_fails_alone():
    rng = np.random.default_rng(8)
    broken = broken_genomes(rng)
    good = [initial_genome(rng, k) for k in range(20)]
    genomes = good[:7] + [g for g, _ in broken] + good[7:]
    jobs = jobs_of(genomes)
    jobs.insert(3, (good[0].copy(2000), -5))        # a bad seed
    episode = EpisodeConfig()
    want = reference([j for j in jobs if j[1] >= 0], episode)
    got = evaluate_batch(jobs, episode, slots=4)
    bad_seed = got.pop(3)
    assert bad_seed.key == 2000 and "seed" in bad_seed.error and bad_seed.fitness == -math.inf
    messages = dict((g.key, m) for g, m in broken)
    for g, w in zip(got, want):
        assert_same(g, w)
        if g.key in messages:
            assert messages[g.key] in g.error and g.fitness == -math.inf, g
            assert g.behaviour == () and g.metrics == {}
        else:
            assert g.error == "" and math.isfinite(g.fitness)


def test_a_failure_after_the_last_job_started_is_reported_once():
    """One lane, three slots: the overflowing genome fails at step 0 when no job is left
    to refill its slot; the last job ends on a fall while the first walks on. The failure
    must be reported for its own job only, never again for an idle slot."""
    rng = np.random.default_rng(8)
    cubes = next(g for g, m in broken_genomes(rng) if "overflow" in m)
    jobs = jobs_of([WALKERS[0], cubes, initial_genome(rng, 5)])
    episode = EpisodeConfig(max_steps=300)
    want = reference(jobs, episode)
    assert want[1].error and want[0].metrics["steps"] == 300 > want[2].metrics["steps"]
    got = evaluate_batch(jobs, episode, slots=3, threads=1)
    for g, w in zip(got, want):
        assert_same(g, w)


def test_a_short_job_list_keeps_both_lanes_busy():
    """96 jobs in 256 slots over two lanes: each lane starts with its half (such a list
    once ran on one lane, at half the speed)."""
    rng = np.random.default_rng(12)
    jobs = jobs_of([initial_genome(rng, k) for k in range(96)])
    episode = EpisodeConfig(max_steps=20, terminate_when_unhealthy=False)
    with BatchEvaluator(episode, slots=256, threads=2) as evaluator:
        results = evaluator.evaluate(jobs)
        assert [int((lane.steps == 20).sum()) for lane in evaluator._lanes] == [48, 48]
    assert [r.key for r in results] == [g.key for g, _ in jobs]


def test_at_the_end_of_a_list_a_lane_takes_its_share_of_what_is_left():
    rng = np.random.default_rng(13)
    genomes = [initial_genome(rng, k) for k in range(10)]
    genomes[5] = broken_genomes(rng)[2][0]          # a cycle: skipped, recorded as failed
    queue = Feed()
    results = queue.put(jobs_of(genomes))
    assert [s[1] for s in queue.take(range(4))] == [0, 1, 2, 3]
    # 6 left, half of them: 3 started, the broken one skipped on the way
    assert [(s[0], s[1]) for s in queue.take(range(10, 18), share=0.5)] == [(10, 4), (11, 6),
                                                                            (12, 7)]
    assert "cycle" in results[5].error
    assert [s[1] for s in queue.take(range(8), share=0.5)] == [8]      # ceil(2 / 2)
    assert [s[1] for s in queue.take(range(8), share=0.5)] == [9]      # ceil(1 / 2)
    assert queue.take(range(8)) == []


def test_episode_config_errors():
    with pytest.raises(ConfigError, match="reward = 'speed': unknown"):
        EpisodeConfig.from_mapping({"reward": "speed"})
    with pytest.raises(ConfigError, match=r"env_id = 'Hopper-v5': unknown"):
        EpisodeConfig.from_mapping({"env_id": "Hopper-v5"})
    with pytest.raises(ConfigError, match=r"unknown key\(s\) \['max_step'\]"):
        EpisodeConfig.from_mapping({"max_step": 10})
    with pytest.raises(ConfigError, match="healthy_z_min"):
        EpisodeConfig(healthy_z_min=2.0)
    with pytest.raises(ConfigError, match="max_steps"):
        EpisodeConfig.from_mapping({"max_steps": 0})


def test_gym_kwargs_reach_the_environment():
    episode = EpisodeConfig.from_mapping({"max_steps": 77, "frame_skip": 5,
                                          "terminate_when_unhealthy": False,
                                          "reset_noise_scale": 0.01, "healthy_z_min": 0.7})
    env = make_env(episode)
    sim = env.unwrapped
    assert (sim.frame_skip, sim._terminate_when_unhealthy, sim._reset_noise_scale,
            sim._healthy_z_range, env.spec.max_episode_steps) == (5, False, 0.01, (0.7, 2.0), 77)
    env.close()
    rng = np.random.default_rng(9)
    jobs = jobs_of([initial_genome(rng, k) for k in range(3)])
    for g, w in zip(evaluate_batch(jobs, episode, slots=2), reference(jobs, episode)):
        assert_same(g, w)
        assert g.metrics["steps"] == 77


def test_evaluator_is_reusable_in_order_and_reports_progress():
    rng = np.random.default_rng(10)
    genomes = [initial_genome(rng, k) for k in range(30)]
    jobs = jobs_of(genomes) + jobs_of(genomes[:3])      # duplicates are fine
    done = []
    with BatchEvaluator(EpisodeConfig(max_steps=200), slots=8) as ev:
        first = ev.evaluate(jobs, progress=done.append)
        assert ev.evaluate([]) == []
        second = ev.evaluate(list(reversed(jobs)))
    assert sum(done) == len(jobs)
    assert [e.key for e in first] == [g.key for g, _ in jobs]
    for a, b in zip(first, reversed(second)):
        assert_same(a, b)


def test_a_served_feed_takes_jobs_as_they_come_with_the_same_results():
    """Jobs put in pieces while the lanes run (a simulator's requests) give the results one
    evaluate() call gives; each piece is answered by its own on_done, the lanes wait for
    work between pieces and stop once the feed is closed."""
    rng = np.random.default_rng(14)
    genomes = [initial_genome(rng, k) for k in range(40)]
    genomes[7] = broken_genomes(rng)[2][0]          # fails in take: answered all the same
    jobs = jobs_of(genomes)
    episode = EpisodeConfig(max_steps=30)
    with BatchEvaluator(episode, slots=8, threads=2) as evaluator:
        whole = evaluator.evaluate(jobs)
        feed, answers = Feed(), {}
        server = threading.Thread(target=evaluator.serve, args=(feed,))
        server.start()
        for start in range(0, 40, 6):
            piece = jobs[start:start + 6]
            feed.put(piece, lambda results, start=start: answers.__setitem__(start, results))
            time.sleep(0.01 * (start % 4))
        feed.put([], lambda results: answers.__setitem__("empty", results))
        feed.close()
        server.join(timeout=60)
        assert not server.is_alive()
    assert answers.pop("empty") == []
    streamed = [r for start in sorted(answers) for r in answers[start]]
    assert [(r.key, r.fitness, r.error, r.metrics) for r in streamed] == \
        [(r.key, r.fitness, r.error, r.metrics) for r in whole]
    assert "cycle" in streamed[7].error
