"""Five more venues tried as a new user would (tests/more_venues.py): whatever the built-in reasoner
plans there passes its own checks (a food court with no kitchen in the scene still reads its menus:
the venue is the scene a need asks for), the story holds (no join without its partner, no split
group, nobody asleep against the clock), and a café of tables of four reads as a café, its chairs
explained by the tables used from them. The activity stage alone, seeds 0-2."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
sys.path[:0] = [str(HERE.parent), str(HERE)]

import more_venues  # noqa: E402
from activity_worlds import graph_only_work, make_activity, world_of  # noqa: E402

from vgact.activity.check import check_activity  # noqa: E402
from vgact.evaluation import story  # noqa: E402
from vgact.evaluation.context import Run  # noqa: E402
from vgact.workdir import Workdir  # noqa: E402

SEEDS = (0, 1, 2)


@pytest.fixture(scope="module")
def works(tmp_path_factory):
    root = tmp_path_factory.mktemp("more_venues")
    return {s.name: graph_only_work(root / "w" / s.name, str(s)) for s in more_venues.write(root / "scenes")}


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("name", sorted(more_venues.SCENES))
def test_plans_pass_their_own_checks_and_hold_as_stories(works, name, seed):
    data = make_activity(works[name], seed=seed)
    world = world_of(works[name])
    world.venue = data["scene_type"]
    assert check_activity(world, data) == []
    sec = story.score(Run(Workdir(works[name])), None)
    for check in ("lonely_joins", "split_groups", "sleep_against_clock", "services_out_of_order"):
        assert sec[check] in (0, "not applicable"), (check, sec["details"].get(check))
    verbs = {s["interaction"]["verb"] for kf in data["keyframes"] for s in kf["states"]}
    assert "sleep" not in verbs


def test_a_food_court_without_a_kitchen_is_a_restaurant_whose_guests_read_the_menu(works):
    data = make_activity(works["food_court"], seed=3)  # (the seed whose plan its own check once refused)
    verbs = {s["interaction"]["verb"] for kf in data["keyframes"] for s in kf["states"]}
    assert data["scene_type"] == "restaurant" and "read menu" in verbs, sorted(verbs)


def test_a_boardgame_cafe_reads_as_a_cafe(works):
    data = make_activity(works["boardgame_cafe"])
    assert data["scene_type"] == "cafe", data["thought"][:300]
    assert "barista" in {c["role"] for c in data["characters"]}


def test_the_venue_meets_a_need_for_a_kind_of_scene(works):
    world = world_of(works["food_court"])
    chair = next(o.name for o in world.objects.values() if o.kind == "chair")
    world.venue = None
    assert "in the scene" in (world.unmet("read menu", chair) or "")
    world.venue = "restaurant"
    assert world.unmet("read menu", chair) is None
