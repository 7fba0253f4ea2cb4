"""The hot path: many genomes' episodes stepped in lockstep, bit-exact with the reference.

`rollout_gymnasium` is the definition; this computes the same numbers for each genome,
bit for bit, at a fraction of the cost: K simulations live in `mujoco.batch.Batch` (GIL
released, bit-identical to a loop of `mj_step`); their observations, networks
(`BatchedNetworks`), controls and rewards are computed by compiled kernels, one call each
side of the physics, with the gymnasium loop's arithmetic; and a slot takes the next genome
the moment its episode ends.

Why lanes: physics is ~90 % of the work, and the Python between two physics calls (the
kernels, refills) would leave a Batch's threads idle if it ran between them. The slots are
split into two lanes, each its own Batch with half the threads and its own loop on its own
thread (act, physics, account, refill); physics and the compiled kernels release the GIL,
so one lane's Python runs while the other's physics does, and neither lane waits for the
other: two independent loops, as two processes would be, sharing only the job queue.

Besides physics, a step costs two compiled calls per lane (observation, networks and
controls; rewards and episode ends), and a genome costs compiling its network and starting
its episode: for episodes of a few dozen steps, that is most of the gap to the physics
ceiling (bench/RESULTS.md).
"""
from __future__ import annotations

import math
import os
import threading
from collections import deque
from concurrent.futures import ThreadPoolExecutor, wait
from typing import Callable, Iterable, Sequence

import numba
import numpy as np
from mujoco import batch as mjbatch

from ..neat.evaluation import Evaluation
from ..neat.genome import Genome, GenomeError
from ..neat.batched import BatchedNetworks, evaluate_slot
from ..neat.network import CompiledNetwork, compile_genome
from .config import EpisodeConfig
from .rewards import (GymReward, IndependentLeg, gym_step, is_healthy, leg_reset, leg_step,
                      leg_value)
from .rollout import NUM_INPUTS, NUM_OUTPUTS, evaluation, failed, make_env, overflow_error
from .pcg64 import reset_noise
from .physics import lean_physics
from .seeds import check_seed

Job = tuple[Genome, int]   # a genome and its episode seed


class _Lane:
    """Slots simulated by one Batch, with their networks, rewards and episode counters."""

    def __init__(self, model, init_qpos, init_qvel, dt, episode: EpisodeConfig, slots: int,
                 threads: int, share: float):
        self.episode, self.slots, self.share = episode, slots, share   # share of all slots
        self.init_qpos, self.init_qvel = init_qpos, init_qvel
        self.batch = mjbatch.Batch(model, slots, nthread=threads)
        bind = self.batch.bind
        # A fresh state row (the integration state mj_resetData leaves), to reset a slot
        # by writing it back: what Batch.reset does, without the per-call validation that
        # costs more than the reset itself. qpos, qvel and ctrl are views of these rows.
        self.batch.reset()
        self.state, self.fresh = self.batch.state, self.batch.state[0].copy()
        self.qpos, self.qvel, self.ctrl = bind("qpos"), bind("qvel"), bind("ctrl")
        self.xanchor, self.geom_xpos, self.geom_xmat = (bind("xanchor"), bind("geom_xpos"),
                                                        bind("geom_xmat"))
        self.nets = BatchedNetworks(slots, NUM_INPUTS, NUM_OUTPUTS)
        self.leg = IndependentLeg(model, episode.th_r, episode.th_l, episode.lope_sigma,
                                  n=slots)
        self.gym = GymReward(dt, (episode.healthy_z_min, episode.healthy_z_max),
                             (episode.healthy_angle_min, episode.healthy_angle_max))
        self.job = np.full(slots, -1)           # index of the job in each slot, -1: idle
        self.key = [0] * slots                  # its genome's key
        self.steps = np.zeros(slots, np.int64)
        self.gym_return = np.zeros(slots)
        self.x_start = np.zeros(slots)
        self.x_before = np.zeros(slots)
        self.action = np.zeros((slots, NUM_OUTPUTS))
        self.ended = np.zeros(slots, np.int64)          # the slots whose episode ended,
        self.finished = np.zeros((slots, len(_FINISHED)))   # and their measures
        self.errors: dict[int, str] = {}        # busy slot -> why its episode failed
        self.ids: np.ndarray | None = None      # slots to step; None: all

    @property
    def busy(self) -> bool:
        return bool((self.job >= 0).any())

    def run(self, feed: "Feed") -> None:
        """Episodes until the feed is closed and drained and every slot idle: observe and
        decide, physics, rewards, refill the slots whose episode ended. Jobs put while the
        lane runs fill its idle slots; a lane with nothing to step waits for them."""
        seen = feed.puts
        while True:
            if not self.busy:
                seen = feed.puts
                if not feed.wait():
                    return
                self.start(feed.take(range(self.slots), self.share))
                continue
            if feed.puts != seen:       # new jobs: the idle slots take their part
                seen = feed.puts
                self.start(feed.take(np.flatnonzero(self.job < 0).tolist(), self.share))
            self.act()
            self.physics()
            ended = self.account()
            if ended:
                feed.record([(i, result) for _, i, result in ended])
                self.start(feed.take([slot for slot, _, _ in ended], self.share))

    def start(self, starts: list[tuple[int, int, CompiledNetwork, int]]) -> None:
        """Begin episodes: (slot, job index, compiled network, seed) each."""
        if starts:
            for slot, job, net, _ in starts:
                self.nets.set(slot, net)
                self.key[slot] = net.key
                self.job[slot] = job
            _begin(np.array([s[0] for s in starts]), np.array([s[3] for s in starts], np.uint64),
                   self.state, self.fresh, self.init_qpos, self.init_qvel,
                   self.episode.reset_noise_scale, self.qpos, self.qvel, self.leg.kernel_args,
                   self.x_start, self.steps, self.gym_return)
        busy = self.job >= 0
        self.ids = None if busy.all() else np.flatnonzero(busy)

    def act(self) -> None:
        """Observe and decide: the controls of every busy slot."""
        if _act(self.job, self.qpos, self.qvel, self.nets.arrays, self.action, self.ctrl,
                self.x_before, self.nets.overflow):
            for slot in np.flatnonzero(self.nets.overflow & (self.job >= 0)).tolist():
                self.errors.setdefault(slot, overflow_error(int(self.steps[slot])))

    def physics(self) -> None:
        """One control step of every busy slot (the GIL is released)."""
        try:
            self.batch.step(self.ids, nstep=self.episode.frame_skip)
        except mjbatch.SimulationError as exc:
            for slot in np.asarray(exc.ids).tolist():
                self.errors.setdefault(slot, f"MuJoCo: {self.batch.error(slot)}")

    def account(self) -> list[tuple[int, int, Evaluation]]:
        """Rewards of the step just simulated; the episodes that ended, as (slot, job,
        evaluation)."""
        n = _account(self.job, self.qpos, self.xanchor, self.geom_xpos, self.geom_xmat,
                     self.x_before, self.action, self.gym.kernel_args, self.leg.kernel_args,
                     self.gym_return, self.steps, self.x_start, self.episode.max_steps,
                     self.episode.terminate_when_unhealthy, self.ended, self.finished)
        if not (n or self.errors):
            return []
        ended = dict(zip(self.ended[:n].tolist(), self.finished[:n].tolist()))
        ended.update((slot, None) for slot in self.errors if slot not in ended)
        results = []
        for slot, measures in ended.items():
            error = self.errors.pop(slot, None)
            result = (failed(self.key[slot], error) if error is not None else
                      evaluation(self.key[slot], self.episode, *measures))
            results.append((slot, int(self.job[slot]), result))
            self.job[slot] = -1
        return results


# What _account records of an episode that ended: rollout.evaluation's arguments
_FINISHED = ("independent_leg", "gym_return", "distance", "steps", "x_end")


@numba.njit(cache=True, nogil=True)
def _begin(ids, seeds, state, fresh, init_qpos, init_qvel, noise_scale, qpos, qvel, leg,
           x_start, steps, gym_return):
    """Slots `ids` at the start of an episode: the state gymnasium's reset(seed) gives
    (mj_resetData, then seeds.initial_state's noise), the rewards and counters at zero."""
    nq, nv = init_qpos.size, init_qvel.size
    noise = np.empty(nq + nv)
    for i in range(ids.size):
        k = ids[i]
        state[k, :] = fresh
        reset_noise(seeds[i], -noise_scale, noise_scale, noise)
        for j in range(nq):
            qpos[k, j] = init_qpos[j] + noise[j]
        for j in range(nv):
            qvel[k, j] = init_qvel[j] + noise[nq + j]
        leg_reset(k, qpos, *leg)
        x_start[k] = qpos[k, 0]
        steps[k] = 0
        gym_return[k] = 0.0


@numba.njit(cache=True, nogil=True)
def _act(job, qpos, qvel, nets, action, ctrl, x_before, overflow):
    """Every busy slot's observation as Walker2d-v5 builds it (qpos[1:], then qvel clipped
    to +-10 as np.clip clips: NaN stays NaN), its network's action, written to the
    controls. A network that overflows gets overflow[k] set and a zero action (its episode
    ends with an error; MuJoCo is spared the NaNs). Returns how many overflowed."""
    ints, floats, values = nets
    nq, nv = qpos.shape[1], qvel.shape[1]
    overflowed = 0
    for k in range(job.size):
        if job[k] < 0:
            continue
        obs = values[k]
        for i in range(1, nq):
            obs[i - 1] = qpos[k, i]
        for i in range(nv):
            v = qvel[k, i]
            obs[nq - 1 + i] = -10.0 if v < -10.0 else (10.0 if v > 10.0 else v)
        if not evaluate_slot(ints[k], floats[k], obs, nq - 1 + nv, action[k]):
            overflow[k] = True
            action[k, :] = 0.0
            overflowed += 1
        ctrl[k, :] = action[k]
        x_before[k] = qpos[k, 0]
    return overflowed


@numba.njit(cache=True, nogil=True)
def _account(job, qpos, xanchor, geom_xpos, geom_xmat, x_before, action, gym, leg,
             gym_return, steps, x_start, max_steps, terminate, ended, finished):
    """The step's rewards for every busy slot, in the reference loop's order (health, gym
    reward, Independent Leg, step count). The episodes that ended (length or health) are
    listed in ended[:n] with their measures (_FINISHED) in finished[:n]; returns n."""
    dt, bounds = gym
    n = 0
    for k in range(job.size):
        if job[k] < 0:
            continue
        healthy = is_healthy(k, qpos, bounds)
        gym_return[k] += gym_step(k, x_before, qpos, action, healthy, dt)
        leg_step(k, qpos, xanchor, geom_xpos, geom_xmat, *leg)
        steps[k] += 1
        if steps[k] >= max_steps or (terminate and not healthy):
            x_end = qpos[k, 0]
            ended[n] = k
            finished[n, 0] = leg_value(k, *leg)
            finished[n, 1] = gym_return[k]
            finished[n, 2] = x_end - x_start[k]
            finished[n, 3] = steps[k]
            finished[n, 4] = x_end
            n += 1
    return n


class BatchEvaluator:
    """Evaluates lists of (genome, seed) jobs; keeps its simulations between calls, since
    the evolver and simulator nodes call it every generation.

    `slots` simulations run at once (more slots: more work per kernel and physics call,
    more memory); `threads` is the number of physics threads (0: all cores), split over
    two lanes when there are two or more.
    """

    def __init__(self, episode: EpisodeConfig, slots: int = 64, threads: int = 0):
        if slots < 1:
            raise ValueError("slots must be >= 1")
        self.episode = episode
        env = make_env(episode)       # the model exactly as gymnasium builds it
        sim = env.unwrapped
        model, qpos0, qvel0, dt = (lean_physics(sim.model), sim.init_qpos.copy(),
                                   sim.init_qvel.copy(), sim.dt)
        env.close()
        threads = threads or os.cpu_count() or 1
        if threads >= 2 and slots >= 2:
            sizes, nthreads = [slots - slots // 2, slots // 2], [threads - threads // 2,
                                                                 threads // 2]
        else:
            sizes, nthreads = [slots], [threads]
        self._lanes = [_Lane(model, qpos0, qvel0, dt, episode, n, t, n / slots)
                       for n, t in zip(sizes, nthreads)]
        self._pool = ThreadPoolExecutor(len(self._lanes)) if len(self._lanes) > 1 else None

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None

    def __enter__(self) -> "BatchEvaluator":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def evaluate(self, jobs: Sequence[Job],
                 progress: Callable[[int], object] | None = None) -> list[Evaluation]:
        """Evaluations of `jobs`, in their order. A genome that cannot be compiled, or
        whose network overflows or simulation fails, gets an Evaluation with `error` set
        (fitness -inf); the others are unaffected. `progress(n)` is told of every n
        evaluations completed (e.g. a tqdm bar's `update`)."""
        feed = Feed(progress)
        results = feed.put(jobs)
        feed.close()
        # Each lane starts with its share of the jobs, so that a list shorter than the
        # slots (a generation's 200 offspring in 256 slots) keeps both lanes busy.
        for lane in self._lanes:
            lane.start(feed.take(range(min(lane.slots, math.ceil(len(jobs) * lane.share)))))
        self.serve(feed)
        return results

    def serve(self, feed: "Feed") -> None:
        """Evaluate what `feed` is given until it is closed and drained (blocks): the lanes
        take jobs as they are put, so work that arrives in pieces (a simulator's requests)
        shares the slots as one list would, with no lane idle while jobs wait."""
        if self._pool is None:
            self._lanes[0].run(feed)
            return
        futures = [self._pool.submit(self._run_lane, lane, feed) for lane in self._lanes]
        wait(futures)          # both lanes stopped before an error is raised
        for future in futures:
            future.result()

    @staticmethod
    def _run_lane(lane: _Lane, feed: "Feed") -> None:
        try:
            lane.run(feed)
        except BaseException:
            feed.close()       # the other lane drains what is queued and stops
            raise


class Feed:
    """Jobs for the lanes of one evaluate() or serve() call, compiled as they are taken,
    and their results; shared by the lanes' threads. `put` adds a list of jobs (its
    `on_done` is called with their evaluations, in order, once all are done), `close` says
    no more will come: the lanes stop when what was put is done."""

    def __init__(self, progress: Callable[[int], object] | None = None):
        self.progress = progress
        self.puts = 0                  # how many puts so far: a lane sees new work by it
        self._todo: deque[tuple[int, Genome, int]] = deque()   # (job id, genome, seed)
        self._owner: dict[int, tuple[_Put, int]] = {}   # job id -> its put, index in it
        self._next_id = 0
        self._closed = False
        self._cond = threading.Condition(threading.Lock())

    def put(self, jobs: Sequence[Job],
            on_done: Callable[[list[Evaluation]], object] | None = None) -> list[Evaluation]:
        """Queue `jobs`; returns the list their evaluations are written to (complete when
        `on_done` is called, or when evaluate()/serve() returns)."""
        batch = _Put(len(jobs), on_done)
        with self._cond:
            if self._closed:
                raise RuntimeError("feed is closed")
            for index, (genome, seed) in enumerate(jobs):
                self._todo.append((self._next_id, genome, seed))
                self._owner[self._next_id] = (batch, index)
                self._next_id += 1
            self.puts += 1
            self._cond.notify_all()
        if not jobs and on_done is not None:
            on_done(batch.results)
        return batch.results

    def close(self) -> None:
        with self._cond:
            self._closed = True
            self._cond.notify_all()

    def wait(self) -> bool:
        """Block until there are jobs to take (True) or the feed is closed and has none
        (False)."""
        with self._cond:
            while not self._todo and not self._closed:
                self._cond.wait()
            return bool(self._todo)

    def take(self, free: Iterable[int], share: float = 1.0
             ) -> list[tuple[int, int, CompiledNetwork, int]]:
        """(slot, job id, compiled network, seed) for the `free` slots, as many as there
        are jobs left but at most `share` of them (rounded up): at the end of a list, a lane
        leaves the other its part rather than run on alone after the other ran dry. A job
        that cannot be run (its genome does not compile, its seed is out of range) is
        recorded as failed and skipped."""
        starts, finished = [], []
        with self._cond:
            limit = math.ceil(len(self._todo) * share)
            free = iter(free)
            slot = next(free, None)
            while slot is not None and self._todo and len(starts) < limit:
                i, genome, seed = self._todo.popleft()
                try:   # GenomeError is a ValueError
                    starts.append((slot, i, compile_genome(genome, NUM_INPUTS, NUM_OUTPUTS),
                                   check_seed(seed)))
                except ValueError as exc:
                    finished += self._record([(i, failed(genome.key, str(exc)))])
                    continue
                slot = next(free, None)
        _announce(finished)
        return starts

    def record(self, done: list[tuple[int, Evaluation]]) -> None:
        with self._cond:
            finished = self._record(done)
        _announce(finished)

    def _record(self, done: list[tuple[int, Evaluation]]) -> list["_Put"]:
        """Store results; the puts this completed (their on_done is called outside the
        lock, so that a slow callback does not stall the other lane)."""
        finished = []
        for i, result in done:
            batch, index = self._owner.pop(i)
            batch.results[index] = result
            batch.left -= 1
            if batch.left == 0 and batch.on_done is not None:
                finished.append(batch)
        if done and self.progress is not None:
            self.progress(len(done))
        return finished


class _Put:
    """One put's evaluations, and how many are still running."""

    def __init__(self, n: int, on_done: Callable[[list[Evaluation]], object] | None):
        self.results: list[Evaluation | None] = [None] * n
        self.left, self.on_done = n, on_done


def _announce(finished: list[_Put]) -> None:
    for batch in finished:
        batch.on_done(batch.results)


def evaluate_batch(jobs: Sequence[Job], episode: EpisodeConfig, slots: int = 64,
                   threads: int = 0,
                   progress: Callable[[int], object] | None = None) -> list[Evaluation]:
    """One-off BatchEvaluator(episode, slots, threads).evaluate(jobs, progress)."""
    with BatchEvaluator(episode, slots, threads) as evaluator:
        return evaluator.evaluate(jobs, progress)
