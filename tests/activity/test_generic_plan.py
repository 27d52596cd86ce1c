"""The generic plan uses what is there (issue 26 part 4): on scenes no venue explains half of
(tests/generic_scenes.py), every object whose use is known is used by someone during the keyframes,
staff are at their stations, visitors come and go, no verb is said at an object that does not
afford it, and the thought names what nobody could explain. (About 1 s a scene: the activity stage.)"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
sys.path[:0] = [str(HERE.parent), str(HERE)]

import generic_scenes  # noqa: E402
from activity_worlds import graph_only_work, make_activity, world_of  # noqa: E402

from vgact.activity import knowledge  # noqa: E402
from vgact.activity.check import check_activity  # noqa: E402

LOOSE = {"wait", "phone", "rest", "stand by", "sit", "leave", "away", "arrive", "absent", ""}
"""What anyone may do anywhere (the planner's fallbacks and a visit's comings and goings)."""


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("generic")
    out = {}
    for scene in generic_scenes.write(root / "scenes"):
        work = graph_only_work(root / "w" / scene.name, str(scene))
        data = make_activity(work)
        out[scene.name] = (world_of(work), data)  # (the world with the affordances.json the activity wrote)
    return out


def afforded(world) -> list:
    """The scene's objects with a use of their own (not seats), usable here (a seat at one used from a seat)."""
    out = []
    for o in world.objects.values():
        if o.entry is None or not o.entry.uses or o.sit:
            continue
        if all(u.pose == "sitting" for u in o.entry.uses) and not world.seats_of(o.name):
            continue
        if all(world.unmet(u.verb, o.name) for u in o.entry.uses):
            continue  # (every use out of reach: a washer with a bench before its door, as affordances.json says)
        out.append(o)
    return out


def states(data):
    return [s for kf in data["keyframes"] for s in kf["states"]]


@pytest.mark.parametrize("name", sorted(generic_scenes.SCENES))
def test_no_venue_explains_these(runs, name):
    world, data = runs[name]
    assert data["scene_type"] == "generic", data["thought"][:300]
    assert generic_scenes.UNKNOWN[name] in data["thought"]  # named as what nobody explains
    assert check_activity(world, data) == []


@pytest.mark.parametrize("name", sorted(generic_scenes.SCENES))
def test_every_afforded_object_is_used(runs, name):
    world, data = runs[name]
    touched = {x for s in states(data) for x in (s.get("reference"), (s.get("interaction") or {}).get("target"))}
    objs = afforded(world)
    assert len(objs) >= 6
    missing = [o.name for o in objs if o.name not in touched]
    assert not missing, missing


@pytest.mark.parametrize("name", sorted(generic_scenes.SCENES))
def test_staff_at_stations_and_visitors_come_and_go(runs, name):
    world, data = runs[name]
    kb = knowledge.load()
    generic = kb.scene_types["generic"].roles["staff"]
    stations = world.of_kind(*generic.home_at)
    staff = [c for c in data["characters"] if c["role"] == "staff" and not c.get("venue")]
    assert bool(staff) == bool(stations)  # (staff where there is a place to serve from)
    assert all(c.get("home") in {o.name for o in stations} for c in staff)
    for c in data["characters"]:  # everyone who serves is at a station of theirs at some keyframe
        role = kb.roles_named(c["role"], c.get("venue") or "generic")[0]
        if role.client or not role.home_at:
            continue
        mine = {o.name for o in world.of_kind(*role.home_at)}
        mine |= {s for o in mine for s in world.seats_of(o)}
        at = {
            x
            for s in states(data)
            if s["character"] == c["id"]
            for x in (s["reference"], s["interaction"].get("target"))
        }
        assert at & mine, (c, at)
    visitors = {c["id"] for c in data["characters"] if kb.roles_named(c["role"], c.get("venue") or "generic")[0].client}
    assert len(visitors) >= 3
    comings = {s["character"] for s in states(data) if s["pose"] == "absent" or s["interaction"]["verb"] == "leave"}
    assert comings & visitors


@pytest.mark.parametrize("name", sorted(generic_scenes.SCENES))
def test_no_verb_is_invented(runs, name):
    world, data = runs[name]
    kb = knowledge.load()
    free = {a.verb for a in kb.activities.values() if not a.at} | {
        a.lead_verb for a in kb.activities.values() if not a.at
    }
    free |= kb.answer_verbs  # (listening to the one who helps, wherever one is)
    for s in states(data):
        verb = s["interaction"]["verb"]
        if verb in LOOSE or verb in free or s["pose"] == "absent":
            continue
        near = [s["reference"], s["interaction"].get("target")] + list(world.served_by(s["reference"]))
        kinds = {world.objects[x].kind for x in near if x in world.objects}
        uses = {u.verb for k in kinds if k in kb.categories for u in kb.categories[k].uses}
        acts = {a.verb for a in kb.activities.values() if set(a.at) & kinds}
        assert verb in uses | acts, (s["character"], verb, s["reference"], kinds)
