"""Meals once, at the household's table (activity/groups.py ``meal_table``, ``to_the_meal``,
``eaten``): one who missed the family meal eats at its table (with the household while it still
eats there), not alone at another table; nobody eats twice in one evening (no going back to a meal
eaten to its end after a trip); on generated homes each character eats in one run at one table."""

from __future__ import annotations

import sys
from pathlib import Path
from types import SimpleNamespace

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from activity_worlds import graph_only_work, make_activity  # noqa: E402

from vgact.activity import clock, groups  # noqa: E402
from vgact.activity.knowledge import load  # noqa: E402
from vgact.activity.state import St  # noqa: E402
from vgact.synth import homes  # noqa: E402

SEATS = {"object_3-chair": "object_1-table", "object_4-chair": "object_1-table", "object_5-chair": "object_2-table"}


class _World:
    """The little of a world the meal checks ask: objects, and the table a chair serves."""

    objects = {**{s: None for s in SEATS}, **{t: None for t in SEATS.values()}}

    def anchor(self, name):
        return SEATS.get(name, name)


def _planner(cur: dict, history: list, minute: int = 18 * 60 + 30, fed=()):
    kb = load()
    family = SimpleNamespace(client=False)
    members = [
        SimpleNamespace(id=c, party="family", user=False, role=family)
        for c in ("character_0", "character_1", "character_2")
    ]
    meals = clock.meal_activities()
    return SimpleNamespace(
        kb=kb,
        cast=SimpleNamespace(members=members),
        members={m.id: m for m in members},
        s=SimpleNamespace(starting=False, cur=cur, history=history, index=0),
        world=_World(),
        clock=clock.Clock(minute, 15),
        activity=lambda n: kb.activities.get(n) if n else None,
        meals_of=lambda c: (c in fed, bool(fed)),
        repertoire=lambda m: {n: 1.0 for n in meals if n in kb.activities},
    )


def _eat(ref: str, act: str) -> St:
    return St("sitting", ref, "eat", SEATS[ref], "eats", act)


def _kf(i: int, states: dict) -> dict:
    return {
        "index": i,
        "states": [
            {"character": c, "pose": s.pose, "reference": s.ref, "interaction": {"verb": s.verb, "target": s.target}}
            for c, s in states.items()
        ],
    }


def _meals():
    kb = load()
    group = next(a for a in kb.activities.values() if a.kind == "group" and a.name in clock.meal_activities())
    alone = next(
        a
        for a in kb.activities.values()
        if a.name in clock.meal_activities() and a.kind != "group" and a.verb == group.verb
    )
    return group, alone


def test_one_who_missed_the_meal_eats_at_its_table():
    group, alone = _meals()
    tables = [SimpleNamespace(name="object_2-table"), SimpleNamespace(name="object_1-table")]
    tv = St("sitting", "object_9-sofa", "watch tv", None, "watches", None)
    held = _eat("object_3-chair", group.name)
    # the meal is over (character_0 watches tv now): its table, not the other one
    r = _planner({"character_0": tv, "character_2": tv}, [_kf(0, {"character_0": held}), _kf(1, {"character_0": tv})])
    m = r.members["character_2"]
    assert [o.name for o in groups.meal_table(r, m, alone, {}, tables)] == ["object_1-table"]
    # held now (planned in this keyframe): that table too
    r = _planner({"character_2": tv}, [])
    assert [o.name for o in groups.meal_table(r, m, alone, {"character_0": held}, tables)] == ["object_1-table"]
    # nobody of the household has eaten and others are home: no table (it eats together first)
    assert groups.meal_table(_planner({}, []), m, alone, {}, tables) == []
    away = St("absent", None, "away", None, "is out", None)
    gone = _planner({"character_0": away, "character_1": away}, [])
    assert groups.meal_table(gone, m, alone, {}, tables) == tables  # (alone at home: any table)


def test_one_who_missed_the_start_comes_to_eat_while_the_household_eats():
    group, alone = _meals()
    held = {"character_0": _eat("object_3-chair", group.name), "character_1": _eat("object_4-chair", group.name)}
    m = SimpleNamespace(id="character_2", party="family", user=False)
    assert groups.to_the_meal(_planner(held, []), m, {}) == [alone.name]
    assert groups.to_the_meal(_planner(held, [], fed={"character_2"}), m, {}) == []  # (no second dinner)
    assert groups.to_the_meal(_planner(held, [], minute=16 * 60), m, {}) == []  # (not a meal time)
    assert groups.to_the_meal(_planner({}, []), m, {}) == []  # (nobody eats now)


def test_a_meal_eaten_to_its_end_is_not_gone_back_to():
    group, _ = _meals()
    r = _planner({}, [])
    st = _eat("object_3-chair", group.name)
    assert groups.eaten(r, st, group.duration[1]) and not groups.eaten(r, st, group.duration[1] - 1)
    assert not groups.eaten(r, St("sitting", "object_9-sofa", "watch tv", None, "", None), 9)
    kb = load()
    before = next(
        n
        for n, a in kb.activities.items()
        if clock.table().hours.get(n) and clock.table().hours[n].fed < 1 and not clock.table().hours[n].meal
    )
    cooking = St("standing", "object_9-stove", kb.activities[before].verb, None, "", before)
    assert groups.put_off(_planner({}, [], minute=19 * 60 + 30, fed={"character_0"}), cooking, lambda: (True, True))
    assert not groups.put_off(_planner({}, [], minute=19 * 60 + 30), cooking, lambda: (False, False))
    left = _eat("object_3-chair", group.name)  # (a meal left for a word or a trip is gone back to)
    assert not groups.put_off(_planner({}, [], minute=19 * 60 + 30, fed={"character_0"}), left, lambda: (True, True))


@pytest.mark.parametrize("n,seed", [(3, 0), (6, 1), (8, 2)])
def test_on_generated_homes_each_eats_once_at_one_table(tmp_path, n, seed):
    d = tmp_path / f"home_{n}_{seed}"
    homes.write(d / "scene", n, seed)
    act = make_activity(graph_only_work(d / "work", str(d / "scene")), seed=seed, characters=4)
    verbs = {load().activities[a].verb for a in clock.meal_activities() if a in load().activities}
    longest = max(load().activities[a].duration[1] for a in clock.meal_activities() if a in load().activities)
    for c in {s["character"] for kf in act["keyframes"] for s in kf["states"]}:
        mine = [(kf["index"], s) for kf in act["keyframes"] for s in kf["states"] if s["character"] == c]
        eating = [(i, s) for i, s in mine if (s.get("interaction") or {}).get("verb") in verbs]
        if not eating:
            continue
        assert len({s["interaction"]["target"] for _, s in eating}) == 1, (c, eating)  # one table
        assert len(eating) <= longest + 1, (c, eating)  # one meal (one due may wait a keyframe)
        seats = {s["reference"] for _, s in eating}
        between = [s["reference"] for i, s in mine if eating[0][0] <= i <= eating[-1][0]]
        assert set(between) <= seats, (c, between)  # one sitting: no leaving the table and coming back to eat
