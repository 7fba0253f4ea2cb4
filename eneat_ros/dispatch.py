"""Handing evaluation work to simulators: the evolver's table of outstanding work.

Plain Python, no ROS: the evolver node feeds it heartbeats, the keys evolution is waiting
for, and incoming results, and it answers which batch goes to which simulator and which
results to accept. Because every genome's episode seed is fixed by the run, a genome may be
evaluated twice (re-assigned after a timeout, say) and both answers are the same; the first
one accepted wins.

- Capacity: a simulator advertises `slots`; it is kept at most `queue_factor * slots` genomes
  outstanding, in requests of at most `request_share * slots` genomes (at least one). Small
  requests and a small lead keep a generation from being handed out in one piece per
  simulator: the simulator answers each request when it is done and gets the next, so the
  faster one takes more of the generation and both finish together, while the lead beyond
  its slots keeps its next genomes waiting when an episode ends.
- Liveness: a simulator not heard from for `heartbeat_timeout_s` is dropped and its
  outstanding genomes go back to the pool; a request older than `request_timeout_s` is
  re-issued to whoever has room (the original may still answer).
- Acceptance: a result counts only if it names a request this dispatcher issued and a genome
  that request carried; everything else is counted as ignored.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field


@dataclass
class Worker:
    worker_id: str
    slots: int
    last_seen: float
    outstanding: set[int] = field(default_factory=set)     # genome keys


@dataclass(frozen=True)
class Assignment:
    request_id: int
    worker_id: str
    keys: tuple[int, ...]


@dataclass
class _Request:
    worker_id: str
    keys: tuple[int, ...]
    issued: float
    open: set[int]


class Dispatcher:
    def __init__(self, heartbeat_timeout_s: float = 5.0, request_timeout_s: float = 300.0,
                 queue_factor: float = 1.25, request_share: float = 0.25,
                 first_request_id: int = 1):
        self.heartbeat_timeout_s = heartbeat_timeout_s
        self.request_timeout_s = request_timeout_s
        self.queue_factor = queue_factor
        self.request_share = request_share
        self.workers: dict[str, Worker] = {}
        self._requests: dict[int, _Request] = {}
        self._next_request = first_request_id
        self.ignored = 0
        self.reassigned = 0

    # ----------------------------------------------------------------------- simulators
    def heartbeat(self, worker_id: str, slots: int, now: float) -> bool:
        """Record a heartbeat; True if this simulator is new (or back after being dropped)."""
        worker = self.workers.get(worker_id)
        if worker is None:
            self.workers[worker_id] = Worker(worker_id, max(1, slots), now)
            return True
        worker.slots = max(1, slots)
        worker.last_seen = now
        return False

    def drop_silent(self, now: float) -> list[str]:
        """Forget simulators whose heartbeats stopped; their work returns to the pool."""
        gone = [w for w, worker in self.workers.items()
                if now - worker.last_seen > self.heartbeat_timeout_s]
        for w in gone:
            del self.workers[w]
            for req in self._requests.values():
                if req.worker_id == w and req.open:
                    self.reassigned += len(req.open)
                    req.open.clear()
        return gone

    # ----------------------------------------------------------------------- work
    def assign(self, pending: list[int], now: float) -> list[Assignment]:
        """Batches for the genomes in `pending` (keys evolution still waits for) that no live
        request covers, spread over simulators in proportion to their free capacity."""
        self._close(set(pending))
        covered = {k for r in self._requests.values() if r.open and
                   now - r.issued <= self.request_timeout_s for k in r.open}
        stale = [r for r in self._requests.values()
                 if r.open and now - r.issued > self.request_timeout_s]
        for r in stale:
            self.reassigned += len(r.open)
            self._release(r)
        todo = [k for k in sorted(pending) if k not in covered]
        out: list[Assignment] = []
        while todo:
            room = {w.worker_id: int(self.queue_factor * w.slots) - len(w.outstanding)
                    for w in self.workers.values()}
            room = {w: r for w, r in room.items() if r > 0}
            if not room:
                break
            total_room = sum(room.values())
            share = min(len(todo), total_room)
            for worker_id in sorted(room):
                if not todo:
                    break
                # Proportional share of what is left, in requests of at most `size`.
                n = min(room[worker_id], max(1, math.ceil(share * room[worker_id] / total_room)),
                        len(todo))
                size = max(1, int(self.request_share * self.workers[worker_id].slots))
                for i in range(0, n, size):
                    out.append(self._issue(worker_id, tuple(todo[i:min(n, i + size)]), now))
                todo = todo[n:]
        return out

    def accept(self, request_id: int, keys: list[int]) -> list[int]:
        """The keys of a result message that may be told to evolution: those the named request
        carried. The caller still skips keys evolution no longer waits for."""
        req = self._requests.get(request_id)
        if req is None:
            self.ignored += len(keys)
            return []
        carried = set(req.keys)
        good = [k for k in keys if k in carried]
        self.ignored += len(keys) - len(good)
        for k in good:
            self._settle(k)
        return good

    def outstanding(self) -> int:
        return sum(len(r.open) for r in self._requests.values())

    # ----------------------------------------------------------------------- internals
    def _issue(self, worker_id: str, keys: tuple[int, ...], now: float) -> Assignment:
        rid = self._next_request
        self._next_request += 1
        self._requests[rid] = _Request(worker_id, keys, now, set(keys))
        self.workers[worker_id].outstanding.update(keys)
        return Assignment(rid, worker_id, keys)

    def _settle(self, key: int) -> None:
        for r in self._requests.values():
            if key in r.open:
                r.open.discard(key)
                worker = self.workers.get(r.worker_id)
                if worker is not None:
                    worker.outstanding.discard(key)

    def _release(self, req: _Request) -> None:
        worker = self.workers.get(req.worker_id)
        if worker is not None:
            worker.outstanding -= req.open
        req.open.clear()

    def _close(self, pending: set[int]) -> None:
        """Settle genomes evolution no longer waits for, and forget finished requests (a late
        answer to one of those can only repeat results already told)."""
        for rid, r in list(self._requests.items()):
            done = r.open - pending
            if done:
                worker = self.workers.get(r.worker_id)
                if worker is not None:
                    worker.outstanding -= done
                r.open -= done
            if pending.isdisjoint(r.keys):
                del self._requests[rid]
