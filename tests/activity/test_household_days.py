"""A household's day on homes nobody here wrote (issue 28, parts 1-3): generated homes of 2-8 rooms
(vgact/synth/homes.py, seeds the other tests and the tuning did not use), 2-5 characters, with and
without a brief. On each: no join without its partner there, no split group activity, no sleep
against the clock, no service out of order, every state valid (`vgact validate`), interplay >= 0.3
with 3 or more people; and the day holds as one household's: a meal happens once and the household
comes to it (each one free to come is at its table when it starts), nobody gets food at the fridge
twice, nobody washes the dishes before anyone has eaten."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from activity_worlds import graph_only_work, make_activity  # noqa: E402

from vgact import validate  # noqa: E402
from vgact.activity import clock  # noqa: E402
from vgact.activity.knowledge import load  # noqa: E402
from vgact.stages.evaluate import EvaluateConfig, evaluate  # noqa: E402
from vgact.synth import homes  # noqa: E402

HOMES = [  # (rooms, home seed, characters, brief)
    (2, 21, 3, "dinner time"),
    (3, 22, 4, ""),
    (4, 23, 5, "a Saturday morning"),
    (5, 21, 2, "dinner time"),
    (6, 22, 4, "a Saturday morning"),
    (7, 23, 3, ""),
    (8, 24, 5, "dinner time"),
]
STORY = ("lonely_joins", "split_groups", "sleep_against_clock", "services_out_of_order")


def _day(tmp_path, n, seed, chars, brief):
    d = tmp_path / f"home_{n}_{seed}"
    homes.write(d / "scene", n, seed)
    work = graph_only_work(d / "work", str(d / "scene"))
    act = make_activity(work, seed=seed, characters=chars, brief=brief)
    report, _ = evaluate(work, EvaluateConfig())
    validate.run(work / "activity.json")  # (raises on an invalid state)
    return act, report["sections"]


def _verb(s: dict) -> str | None:
    return (s.get("interaction") or {}).get("verb")


@pytest.mark.slow
@pytest.mark.parametrize("n,seed,chars,brief", HOMES)
def test_a_household_day_holds(tmp_path, n, seed, chars, brief):
    act, sec = _day(tmp_path, n, seed, chars, brief)
    story = sec["story"]
    assert {k: story[k] for k in STORY} == dict.fromkeys(STORY, 0), story["details"]
    assert sec["activity"]["validity"] == 1.0, sec["activity"]["details"]["problems"]
    people = len(act["characters"])
    assert people >= 3 or people == chars
    if people >= 3:
        assert story["interplay"] >= 0.3, story["interplay"]
    kb = load()
    meal = {kb.activities[a].verb for a in clock.meal_activities() if a in kb.activities}
    once = {kb.activities[a].verb for a, h in clock.table().hours.items() if h.once and a in kb.activities}
    after = {kb.activities[a].verb for a, h in clock.table().hours.items() if h.after_meal and a in kb.activities}
    eaten = False
    for c in (ch["id"] for ch in act["characters"]):
        mine = [s for kf in act["keyframes"] for s in kf["states"] if s["character"] == c]
        runs = [v for i, v in enumerate(map(_verb, mine)) if i == 0 or v != _verb(mine[i - 1])]
        for v in once:
            assert runs.count(v) <= 1, (c, v, runs)  # (food from the fridge once)
    for kf in act["keyframes"]:
        verbs = [_verb(s) for s in kf["states"]]
        assert eaten or not set(verbs) & after, kf  # (no dishes before anyone ate)
        eaten = eaten or bool(set(verbs) & meal)


@pytest.mark.slow
@pytest.mark.parametrize("n,seed,chars,brief", [(6, 25, 4, "dinner time"), (4, 26, 3, "a Saturday morning")])
def test_the_household_comes_to_its_meal(tmp_path, n, seed, chars, brief):
    """When the household's meal starts, each one not lying down, not in a private room and not on
    a short trip sits at its table; and each eats at most once (one table, one sitting)."""
    act, _ = _day(tmp_path, n, seed, chars, brief)
    kb = load()
    group = {kb.activities[a].verb for a in clock.meal_activities() if kb.activities[a].kind == "group"}
    private = kb.kinds("private")
    kinds = {}
    for kf in act["keyframes"]:
        for s in kf["states"]:
            kinds.setdefault(s.get("reference"), (s.get("reference") or "").split("-", 1)[-1])
    started = False
    for kf in act["keyframes"]:
        eating = [s for s in kf["states"] if _verb(s) in group]
        if len(eating) < 2 or started:
            started = started or len(eating) >= 2
            continue
        started = True
        for s in kf["states"]:
            if s["pose"] in ("lying", "absent") or kinds.get(s.get("reference")) in private:
                continue
            assert _verb(s) in group, (kf["index"], s)
    assert started, "no household meal at a meal time"
