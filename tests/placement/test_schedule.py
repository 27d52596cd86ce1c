"""The early-stopping rule of the annealer's Schedule, on made-up best costs (no scene): when a
group settles, stalls or waits for its replicas, that ready groups explore on until all are,
the polish that follows, and that ``early_stop = false`` is the plain geometric schedule."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from vgact.placement.anneal import POLISH, Schedule
from vgact.placement.config import PlaceConfig

CFG = PlaceConfig()
K = CFG.iterations


def run(sched: Schedule, costs, steps: int):
    """Feed ``costs(k)`` (per row) for ``steps`` steps; the step at which each row started polishing."""
    started = np.full(len(sched.phase), -1)
    for k in range(steps):
        sched.update(k, np.asarray(costs(k), float))
        started[(sched.phase != Schedule.EXPLORE) & (started < 0)] = k
        if sched.finished:
            break
    return started


def test_full_schedule_is_the_geometric_one_and_never_stops():
    sched = Schedule(dataclasses.replace(CFG, early_stop=False), 3, K)
    for k in (0, 400, K - 1):
        assert not sched.update(k, np.zeros(3)).any()
    assert not sched.finished and (sched.phase == Schedule.EXPLORE).all()
    k_anneal = round(K * (1 - POLISH))
    T, SX, SY = sched.at(600)
    t = CFG.t_start * (CFG.t_end / CFG.t_start) ** (600 / (k_anneal - 1))
    assert np.allclose(T, t) and np.allclose(SX, max(CFG.step_xy * math.sqrt(t / CFG.t_start), CFG.step_xy_min))
    T, SX, _ = sched.at(K - 1)
    assert np.allclose(T, 1e-12) and np.allclose(SX, CFG.step_xy_min * 0.1)


def test_a_group_under_the_threshold_cools_then_settles_after_the_window():
    sched = Schedule(CFG, 1, K)
    restart = sched.update(0, np.array([0.2]))
    assert not restart.any() and sched.at(1)[0][0] > 0.1  # still hot above the threshold
    assert sched.update(1, np.array([0.001]))[0]  # under it: back to its best, at the low temperature
    assert sched.at(2)[0][0] == CFG.satisfied * Schedule.COOL
    started = run(Schedule(CFG, 1, K), lambda k: [0.2] if k == 0 else [0.001], 200)
    assert started[0] == 1 + CFG.settle_window  # no gain for the window (a lone chain agrees with itself)


def test_replicas_that_disagree_above_a_tenth_of_the_threshold_wait_longer():
    # two replicas of one group (same sibling) at 0.03 and 0.02: a local minimum each, maybe
    lone = run(Schedule(CFG, 2, K, sibling=np.array([0, 0])), lambda k: [0.03, 0.02], 400)
    assert (lone == CFG.settle_window * Schedule.LONGER).all()
    # the same costs found by both chains: they agree, and settle after the short window
    agree = run(Schedule(CFG, 2, K, sibling=np.array([0, 0])), lambda k: [0.02, 0.0205], 400)
    assert (agree == CFG.settle_window).all()
    # close to zero nobody waits for agreement
    low = run(Schedule(CFG, 2, K, sibling=np.array([0, 0])), lambda k: [0.004, 0.3], 400)
    assert (low == CFG.settle_window).all()  # and the far worse replica is done with it


def test_ready_groups_explore_until_every_group_is_ready():
    # row 0 settles at once, row 1 (another group) only improves until step 60
    costs = lambda k: [0.001, max(0.3 - 0.005 * k, 0.002)]  # noqa: E731
    started = run(Schedule(CFG, 2, K), costs, 400)
    assert started[0] == started[1] > CFG.settle_window
    assert started[1] >= 60


def test_an_infeasible_group_stalls_after_its_budget():
    started = run(Schedule(CFG, 2, K), lambda k: [0.8, 0.001], K)
    assert started[0] == CFG.stall_steps and started[1] == started[0]


def test_polish_grows_on_gains_shrinks_otherwise_and_stops_when_converged():
    sched = Schedule(CFG, 3, K)
    sched.phase[:], sched.polishing = Schedule.DESCEND, True
    sched.prev[:] = [0.01, 0.01, 0.0]
    sched.scale[:] = 0.5
    sched.update(0, np.array([0.009, 0.01, 0.0]))  # row 0 gained, row 1 did not, row 2 is at zero
    assert sched.scale[0] == 0.5 * Schedule.POLISH_GROW and sched.scale[1] == 0.5 * Schedule.POLISH_SHRINK
    assert sched.phase[2] == Schedule.DONE
    T, SX, _ = sched.at(1)
    assert T[0] == 1e-12 and SX[0] == sched.xy0 * sched.scale[0]
    k = 1
    while sched.phase[1] != Schedule.DONE:
        sched.update(k, np.array([0.009 - 1e-6 * k, 0.01, 0.0]))
        k += 1
    assert sched.scale[1] < sched.scale_end and sched.phase[0] == Schedule.DESCEND  # row 0 keeps gaining
    while not sched.finished:
        sched.update(k, np.array([0.009 - 1e-6 * k, 0.01, 0.0]))
        k += 1
    assert sched.q[0] == CFG.settle_steps  # the polish budget


def test_a_replica_no_better_than_a_stalled_one_stops_with_it():
    # both replicas of one infeasible group: row 0 stops improving at once, row 1 improves until
    # step 100 but stays worse than row 0: it cannot better the group's answer, so it stops with row 0
    worse = lambda k: [0.8, max(1.2 - 0.002 * k, 1.0)]  # noqa: E731
    started = run(Schedule(CFG, 2, K, sibling=np.array([0, 0])), worse, K)
    assert (started == CFG.stall_steps).all()
    # a replica that does better than the stalled one keeps its own budget
    better = lambda k: [0.8, max(0.79 - 0.002 * k, 0.5)]  # noqa: E731
    started = run(Schedule(CFG, 2, K, sibling=np.array([0, 0])), better, K)
    assert started[0] == started[1] > CFG.stall_steps
    # without replicas each group keeps its own budget
    started = run(Schedule(CFG, 2, K), worse, K)
    assert started[0] == started[1] > CFG.stall_steps


def test_a_replica_better_than_a_settled_one_goes_on():
    # row 0 settles at 0.03 after the longer window; row 1 (same group) is still descending
    # below it: the group's answer may be row 1's, so it keeps exploring until it settles itself
    costs = lambda k: [0.03, max(0.02 - 0.0005 * k, 0.001)]  # noqa: E731
    sched = Schedule(CFG, 2, K, sibling=np.array([0, 0]))
    ready_at = np.full(2, -1)
    for k in range(400):
        sched.update(k, np.asarray(costs(k), float))
        ready_at[sched.ready & (ready_at < 0)] = k
        if sched.polishing:
            break
    assert ready_at[0] == CFG.settle_window * Schedule.LONGER
    assert ready_at[1] >= 38 + CFG.settle_window  # its descent ends at step 38, then its own window
    # a replica worse than the settled one is done with it
    started = run(Schedule(CFG, 2, K, sibling=np.array([0, 0])), lambda k: [0.004, 0.3], 400)
    assert (started == CFG.settle_window).all()
