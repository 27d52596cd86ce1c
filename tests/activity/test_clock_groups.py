"""The activity's clock (activity/clock.py) and shared group activities (activity/groups.py),
measured on generated box-only homes (vgact/synth/homes.py): interplay, no lonely join, no split
group, no sleep against the clock, every state valid; and the story checks fail on a broken plan."""

from __future__ import annotations

import copy
import statistics
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from activity_worlds import graph_only_work, make_activity  # noqa: E402

from vgact.activity import clock  # noqa: E402
from vgact.evaluation import story  # noqa: E402
from vgact.evaluation.context import Run  # noqa: E402
from vgact.synth import homes  # noqa: E402
from vgact.synth.scenes import layout_problems  # noqa: E402
from vgact.workdir import Workdir  # noqa: E402


def test_clock_reads_the_brief_and_the_venue():
    assert clock.from_brief("a Saturday morning at home") == 9 * 60 + 30
    assert clock.from_brief("dinner time") == 18 * 60 + 45
    assert clock.from_brief("the party starts at 7 pm") == 19 * 60
    assert clock.from_brief("at 21:15, after the film") == 21 * 60 + 15
    assert clock.from_brief("a quiet day") is None
    assert clock.make("home").label(0) == "18:00"
    c = clock.make("office", "", None)
    assert (c.label(0), c.label(4)) == ("10:00", "11:00")
    assert clock.make("restaurant", "at 3 am").label(0) == "11:30"  # (its customers come while it is open)
    assert clock.make("home", "", {"time_of_day": "07:10", "minutes_per_keyframe": 5}).label(2) == "07:20"


def test_clock_shapes_the_weights():
    evening, night = clock.Clock(18 * 60, 15), clock.Clock(23 * 60, 15)
    w = {"sleep": 1.0, "family_meal": 1.0, "watch_tv": 1.0}
    assert "sleep" not in clock.shape(evening, w, 0) and "sleep" in clock.shape(night, w, 0)
    assert clock.shape(evening, w, 2)["family_meal"] > clock.shape(night, w, 0)["family_meal"]
    assert clock.shape(None, w, 0) == w
    assert clock.within(30, (23 * 60, 7 * 60)) and not clock.within(12 * 60, (23 * 60, 7 * 60))


def test_generated_homes_keep_the_layout_rules():
    for n in range(2, 9):
        for seed in range(3):
            data, _ = homes.home(n, seed).build()
            assert not layout_problems(data), (n, seed)
    assert {homes.home(n, s).name.split("_")[-1] for n in (5, 6, 7, 8) for s in range(6)} == {"band", "hall"}


def _story(tmp_path: Path, n: int, seed: int, people: int = 4) -> tuple[dict, dict]:
    d = tmp_path / f"home_{n}_{seed}"
    homes.write(d / "scene", n, seed)
    w = graph_only_work(d / "work", str(d / "scene"))
    act = make_activity(w, seed=seed, characters=people)  # (the stage checks every state: valid)
    return act, story.score(Run(Workdir(w)), None)


def _holds(act: dict, r: dict) -> None:
    assert act["time_of_day"] and all(kf["time"] for kf in act["keyframes"])
    assert r["lonely_joins"] == 0, r["details"].get("lonely_joins")
    assert r["split_groups"] == 0, r["details"].get("split_groups")
    assert r["sleep_against_clock"] == 0, r["details"].get("sleep_against_clock")
    assert r["interplay"] >= 0.3


@pytest.mark.parametrize("n,seed", [(3, 0), (6, 1), (8, 2)])
def test_a_household_story_holds_together_on_generated_homes(tmp_path, n, seed):
    _holds(*_story(tmp_path, n, seed))


@pytest.mark.slow
def test_household_stories_over_the_room_sweep(tmp_path):
    shares = []
    for n in range(2, 9):
        for seed in range(4):
            act, r = _story(tmp_path, n, seed, 3 + seed % 3)
            _holds(act, r)
            shares.append(r["interplay"])
    assert statistics.median(shares) >= 0.4


def test_the_story_checks_fail_on_a_broken_household_plan(tmp_path):
    act, _ = _story(tmp_path, 6, 1)
    kfs = act["keyframes"]
    eat = next((kf, s) for kf in kfs for s in kf["states"] if s["thought"].startswith("joins character_"))
    kf, joiner = eat
    leader = joiner["thought"].split(":")[0].split()[-1]
    broken = copy.deepcopy(act)
    bk = next(k for k in broken["keyframes"] if k["index"] == kf["index"])
    lead = next(s for s in bk["states"] if s["character"] == leader)
    lead.update(pose="lying", interaction={"verb": "sleep", "target": None}, thought="goes to bed")
    assert story.lonely_joins(broken, lambda n: None, lambda r: r, set(), set())
    assert story.sleep_against_clock(broken, set())
    other = next(
        s
        for s in bk["states"]
        if s["character"] != leader and s["interaction"]["verb"] == joiner["interaction"]["verb"]
    )
    other["interaction"]["target"] = "object_999-table"
    assert story.split_groups(broken, lambda r: r, {joiner["interaction"]["verb"]}, set())


def test_meals_once_and_dishes_after_one():
    evening = clock.Clock(18 * 60 + 30, 15)
    w = {"family_meal": 1.0, "eat": 1.0, "wash_dishes": 1.0, "watch_tv": 1.0}
    hungry = clock.shape(evening, w, 0, lambda: (False, False))
    assert "wash_dishes" not in hungry and hungry["family_meal"] > 1.0
    fed = clock.shape(evening, w, 0, lambda: (True, True))
    assert "family_meal" not in fed and "eat" not in fed and "wash_dishes" in fed  # (a meal happens once)
    hist = [{"index": 0, "states": [{"character": "character_1", "interaction": {"verb": "eat"}}]}]
    assert clock.meals(hist, {"eat"}, "character_1")[:2] == (True, True)
    assert clock.meals(hist, {"eat"}, "character_2")[:2] == (False, True)
    assert clock.meals(hist, {"eat"}, "character_1", {"eat": "eat", "cook": "cook"}).done == {"eat"}


def test_food_from_the_fridge_once():
    w = {"get_food": 1.0, "watch_tv": 1.0}
    noon = clock.Clock(12 * 60, 15)
    assert "get_food" in clock.shape(noon, w, 0, lambda: clock.Meals(False, False, frozenset()))
    got = clock.shape(noon, w, 0, lambda: clock.Meals(False, False, frozenset({"get_food"})))
    assert "get_food" not in got and "watch_tv" in got


class _World:
    """The little of a world the group checks ask: objects, and the table a chair serves."""

    def __init__(self, seats: dict[str, str], others=()):
        self.objects = {**{s: None for s in seats}, **{t: None for t in seats.values()}, **{o: None for o in others}}
        self._seats = seats

    def anchor(self, name):
        return self._seats.get(name, name)

    def seats_of(self, table):
        return [s for s, t in self._seats.items() if t == table]


def _planner(cur: dict, world: _World):
    from types import SimpleNamespace

    members = [SimpleNamespace(id=c, party="family", user=False) for c in sorted(cur)]
    return SimpleNamespace(
        cast=SimpleNamespace(members=members),
        members={m.id: m for m in members},
        s=SimpleNamespace(starting=False, cur=cur),
        world=world,
    )


def test_a_party_joins_its_group_where_it_is_held_and_joins_name_one_there():
    from types import SimpleNamespace

    from vgact.activity import groups
    from vgact.activity.state import St

    world = _World(
        {"object_3-chair": "object_1-table", "object_4-chair": "object_1-table", "object_5-chair": "object_2-table"}
    )
    cur = {
        "character_0": St("sitting", "object_3-chair", "eat", "object_1-table", "eats", "family_meal"),
        "character_1": St("sitting", "object_4-chair", "eat", "object_1-table", "eats", "family_meal"),
        "character_2": St("lying", "object_9-bed", "sleep", None, "sleeps", "sleep"),
    }
    r = _planner(cur, world)
    tables = [SimpleNamespace(name="object_2-table"), SimpleNamespace(name="object_1-table")]
    meal = SimpleNamespace(verb="eat", name="family_meal")
    m = r.members["character_2"]
    assert [o.name for o in groups.where_held(r, m, meal, {}, tables)] == ["object_1-table"]
    assert groups.where_held(r, m, SimpleNamespace(verb="play", name="game"), {}, tables) == tables
    new = {
        "character_0": cur["character_0"],
        "character_1": St(
            "sitting", "object_4-chair", "eat", "object_1-table", "joins character_2: eats", "family_meal"
        ),
        "character_2": cur["character_2"],
    }
    groups._true_joins(r, new)
    assert new["character_1"].thought == "joins character_0: eats"
    assert groups.leaders(new) == {"character_0"}
    alone = {"character_1": St("sitting", "object_4-chair", "eat", "object_1-table", "joins character_2: eats", None)}
    groups._true_joins(r, alone)
    assert alone["character_1"].thought == "eats"


def test_a_reader_fetches_a_book_from_the_shelf_first_and_reads_coming_back(tmp_path):
    """activities.toml ``fetch``: where the home has a bookshelf (tiny), one who sits down to read
    fetches a book from it first and reads on coming back; without one (the apartment), nobody does."""
    from vgact.activity.knowledge import load

    kb = load()
    reader = next(a for a in kb.activities.values() if a.fetch)
    trip = kb.activities[reader.fetch]
    trips = 0
    for seed in range(3):
        act = make_activity(graph_only_work(tmp_path / f"tiny_{seed}", "tiny"), seed=seed)
        kfs = act["keyframes"]
        for i, kf in enumerate(kfs):
            for st in kf["states"]:
                if (st.get("interaction") or {}).get("verb") != trip.verb:
                    continue
                trips += 1
                assert st["pose"] == "standing" and "bookshelf" in st["reference"], st
                if i + 1 < len(kfs):
                    [nxt] = [s for s in kfs[i + 1]["states"] if s["character"] == st["character"]]
                    assert (nxt["interaction"] or {}).get("verb") == reader.verb, (seed, i, nxt)
    assert trips, "nobody fetched a book in tiny (seeds 0-2)"
    act = make_activity(graph_only_work(tmp_path / "apartment", "apartment"), seed=0)
    assert all((s.get("interaction") or {}).get("verb") != trip.verb for kf in act["keyframes"] for s in kf["states"])
