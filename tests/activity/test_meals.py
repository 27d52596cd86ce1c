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
        SimpleNamespace(id=c, party="family", user=False, role=family, arrives=False)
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
        repertoire=lambda m, **kw: {n: 1.0 for n in meals if n in kb.activities},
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
    assert groups.eaten(r, st, group.duration[0]) and not groups.eaten(r, st, group.duration[0] - 1)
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


def _cook():
    """An activity that serves the group meal (clock.toml ``serves``: the cooking)."""
    kb = load()
    name = next(a for a, h in sorted(clock.table().hours.items()) if h.serves and a in kb.activities)
    return kb.activities[name], clock.table().hours[name].serves


def test_the_cook_serves_the_meal_at_its_time_once():
    cook, served = _cook()
    group, _ = _meals()
    assert served == group.name
    cooking = {"character_0": St("standing", "object_9-stove", cook.verb, None, "cooks", cook.name)}
    m = SimpleNamespace(id="character_0", party="family", user=False)
    assert groups.meal_ready(_planner(cooking, [], minute=19 * 60), m) == [group.name]
    assert groups.meal_ready(_planner(cooking, [], minute=16 * 60), m) == []  # (not the meal's time)
    assert groups.meal_ready(_planner(cooking, [], minute=19 * 60, fed={"character_1"}), m) == []  # (eaten)
    tv = {"character_0": St("sitting", "object_9-sofa", "watch tv", None, "watches", None)}
    assert groups.meal_ready(_planner(tv, [], minute=19 * 60), m) == []  # (it did not cook)


class _Led:
    """A seat ledger of one seat each: who is where."""

    def __init__(self, taken=()):
        self.taken = set(taken)

    def free(self, ref, pose, who, soft=False):
        return ref not in self.taken

    def put(self, ref, pose, who):
        self.taken.add(ref)

    def drop(self, ref, pose, who):
        self.taken.discard(ref)


def test_a_word_across_the_table_not_getting_up_from_dinner():
    import random

    group, _ = _meals()
    cur = {"character_0": _eat("object_3-chair", group.name), "character_1": _eat("object_4-chair", group.name)}
    r = _planner(cur, [])
    r.s.dwell, r.s.rng = {"character_0": 1, "character_1": 1}, random.Random(0)
    new: dict = {}
    assert groups.table_talk(r, ["character_0", "character_1"], _Led(), new)
    [(c, st)] = new.items()
    assert st.ref == cur[c].ref and st.target in cur and st.target != c and "over the meal" in st.thought
    r.s.dwell = {"character_0": group.duration[0], "character_1": 1}  # (one has eaten its shortest: it may go)
    assert not groups.table_talk(r, ["character_0", "character_1"], _Led(), {})
    alone = _planner({"character_0": cur["character_0"]}, [])
    alone.s.dwell, alone.s.rng = {"character_0": 1}, random.Random(0)
    assert not groups.table_talk(alone, ["character_0"], _Led(), {})  # (nobody to talk to)


def test_what_one_does_once_is_not_gone_back_to():
    kb = load()
    name = next(a for a, h in sorted(clock.table().hours.items()) if h.once and a in kb.activities)
    st = St("standing", "object_9-fridge", kb.activities[name].verb, None, "", name)
    r = _planner({}, [], minute=16 * 60)
    assert groups.put_off(r, st, lambda: clock.Meals(False, False, frozenset({name})))
    assert not groups.put_off(r, st, lambda: clock.Meals(False, False, frozenset()))


def test_the_household_gathers_at_its_meal():
    group, _ = _meals()
    kb = load()
    sofa = next(c for c in kb.categories if c not in kb.kinds("private") and kb.categories[c].sit)
    loo = next(iter(sorted(kb.kinds("private"))))
    objs = {"object_3-chair": "chair", "object_4-chair": "chair", "object_5-chair": "chair"}
    objs |= {"object_1-table": "table", "object_9-sofa": sofa, "object_8-x": loo}

    class World(_World):
        objects = {n: SimpleNamespace(kind=k) for n, k in objs.items()}

        def anchor(self, name):
            return "object_1-table" if objs.get(name) == "chair" else name

        def seats_of(self, table):
            return sorted(s for s, k in objs.items() if k == "chair" and table == "object_1-table")

    tv = St("sitting", "object_9-sofa", "watch tv", None, "watches", None)
    new = {"character_0": _eat("object_3-chair", group.name), "character_1": tv, "character_2": tv}
    r = _planner(dict(new), [])
    r.world = World()
    r.say = lambda a, obj, partner=None: f"has a meal at {obj}"
    r.path = lambda a, b: ""
    led = _Led({"object_3-chair", "object_9-sofa"})
    groups.gather(r, new, led)
    assert all(new[c].verb == group.verb and objs[new[c].ref] == "chair" for c in new), new  # (tv waits: dinner)
    assert new["character_1"].thought.startswith("joins character_0: ")
    apart = {"character_0": _eat("object_3-chair", group.name), "character_2": tv}
    apart["character_1"] = St("sitting", "object_8-x", "use", "object_8-x", "", None)  # (in a private room)
    r = _planner(dict(apart), [], fed={"character_2"})  # (one has eaten already: no second dinner)
    r.world, r.say, r.path = World(), lambda a, obj, partner=None: "", lambda a, b: ""
    groups.gather(r, apart, _Led({"object_3-chair"}))
    assert apart["character_1"].ref == "object_8-x" and apart["character_2"] == tv


def test_a_meal_ends_on_time():
    group, _ = _meals()
    tv = St("sitting", "object_9-sofa", "watch tv", None, "watches", None)
    r = _planner({"character_0": _eat("object_3-chair", group.name), "character_1": tv}, [])
    r.s.dwell = {"character_0": group.duration[1], "character_1": 9}
    assert groups.eaten_long(r, "character_0") and not groups.eaten_long(r, "character_1")
    r.s.dwell["character_0"] = group.duration[1] - 1
    assert not groups.eaten_long(r, "character_0")
