"""The evolver's work table: capacity, liveness, re-assignment and acceptance.

Tests about capacity and liveness with a handful of slots ask for one request per simulator
(request_share=1.0), as dispatch did before requests were capped at a quarter of the slots;
the request sizes themselves are tested on their own."""
from eneat_ros.dispatch import Dispatcher


def keys_of(assignments):
    return sorted(k for a in assignments for k in a.keys)


def test_work_is_spread_by_capacity_and_never_given_twice():
    d = Dispatcher(queue_factor=1.0)
    d.heartbeat("a", 4, now=0.0)
    d.heartbeat("b", 2, now=0.0)
    first = d.assign(list(range(10)), now=0.0)
    by_worker = {}
    for a in first:
        by_worker.setdefault(a.worker_id, []).extend(a.keys)
    assert {w: len(k) for w, k in by_worker.items()} == {"a": 4, "b": 2}
    assert d.assign(list(range(10)), now=1.0) == []             # all full
    assert len(set(keys_of(first))) == 6


def test_results_free_capacity_and_close_requests():
    d = Dispatcher(queue_factor=1.0, request_share=1.0)
    d.heartbeat("a", 3, now=0.0)
    (a,) = d.assign([1, 2, 3, 4, 5], now=0.0)
    assert a.keys == (1, 2, 3)
    assert d.accept(a.request_id, [1, 2, 3]) == [1, 2, 3]
    (b,) = d.assign([4, 5], now=0.1)
    assert b.keys == (4, 5) and b.request_id != a.request_id


def test_unknown_requests_and_foreign_keys_are_ignored_and_counted():
    d = Dispatcher(request_share=1.0)
    d.heartbeat("a", 2, now=0.0)
    (a,) = d.assign([1, 2], now=0.0)
    assert d.accept(999, [1, 2]) == []
    assert d.accept(a.request_id, [2, 7]) == [2]
    assert d.ignored == 3


def test_silent_simulator_loses_its_work_to_another():
    d = Dispatcher(heartbeat_timeout_s=2.0, queue_factor=1.0, request_share=1.0)
    d.heartbeat("a", 4, now=0.0)
    (a,) = d.assign([1, 2, 3], now=0.0)
    d.heartbeat("b", 4, now=1.0)
    assert d.assign([1, 2, 3], now=1.0) == []                   # still covered by a
    d.heartbeat("b", 4, now=3.0)
    assert d.drop_silent(now=3.0) == ["a"]
    (b,) = d.assign([1, 2, 3], now=3.0)
    assert b.worker_id == "b" and b.keys == (1, 2, 3)
    assert d.reassigned == 3
    # The dropped simulator's late answer is still valid: same seeds, same results.
    assert d.accept(a.request_id, [1]) == [1]


def test_overdue_request_is_reissued():
    d = Dispatcher(request_timeout_s=10.0, queue_factor=2.0)
    d.heartbeat("a", 2, now=0.0)
    d.heartbeat("b", 2, now=0.0)
    first = d.assign([1, 2], now=0.0)
    assert keys_of(first) == [1, 2]
    for t in (5.0, 11.0):
        d.heartbeat("a", 2, now=t)
        d.heartbeat("b", 2, now=t)
    again = d.assign([1, 2], now=11.0)
    assert keys_of(again) == [1, 2] and d.reassigned == 2


def test_genomes_told_elsewhere_are_settled():
    d = Dispatcher(queue_factor=1.0, request_share=1.0)
    d.heartbeat("a", 2, now=0.0)
    d.assign([1, 2], now=0.0)
    # Evolution no longer waits for 1 and 2 (told from another request): a has room again.
    (b,) = d.assign([3, 4], now=0.5)
    assert b.keys == (3, 4)


def test_new_simulator_gets_work_mid_run():
    d = Dispatcher(queue_factor=1.0, request_share=1.0)
    d.heartbeat("a", 2, now=0.0)
    d.assign(list(range(6)), now=0.0)
    assert d.heartbeat("late", 3, now=1.0) is True
    (b,) = d.assign(list(range(6)), now=1.0)
    assert b.worker_id == "late" and b.keys == (2, 3, 4)


def test_a_generation_goes_out_in_small_requests_with_a_small_lead():
    """200 genomes, two simulators of 64 slots: requests of 16, 80 outstanding each (not
    the generation in two halves); each answered request brings one more."""
    d = Dispatcher()
    d.heartbeat("a", 64, now=0.0)
    d.heartbeat("b", 64, now=0.0)
    pending = list(range(200))
    first = d.assign(pending, now=0.0)
    assert {len(a.keys) for a in first} == {16}
    assert {w: sum(len(a.keys) for a in first if a.worker_id == w) for w in "ab"} == \
        {"a": 80, "b": 80}
    assert len(set(keys_of(first))) == 160
    done = next(a for a in first if a.worker_id == "b")
    assert d.accept(done.request_id, list(done.keys)) == list(done.keys)
    pending = [k for k in pending if k not in done.keys]
    (more,) = d.assign(pending, now=0.1)
    assert more.worker_id == "b" and len(more.keys) == 16
    assert not set(more.keys) & set(keys_of(first))
