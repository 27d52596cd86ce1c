"""A restaurant's service read as a story: the waiters take a table's order together, a guest who
is brought the food eats it, the staff go to guests who wait, a party does not all leave for the
toilet at once, and guests waiting for their food talk rather than phone. On the restaurant
fixture and on a bistro of the tests' own (no room polygons, a bar of four stools, a table for two).
Staff serve waiting parties in turn: the story section's slow_service check flags a party kept
waiting while a waiter stands by, and finds none on the staffed fixtures."""

from __future__ import annotations

import collections
import sys
from pathlib import Path

import pytest

from activity_worlds import graph_only_work, make_activity

from vgact import io

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import room_scenes  # noqa: E402


@pytest.fixture(scope="module")
def service_works(tmp_path_factory):
    root = tmp_path_factory.mktemp("service")
    scene = root / "bistro"
    scene.mkdir()
    io.write_json(scene / "scene.json", room_scenes.bistro(), "scene")
    return {
        "restaurant": graph_only_work(root / "w_restaurant", "restaurant"),
        "bistro": graph_only_work(root / "w_bistro", scene),
    }


def _runs(data) -> dict[str, list[dict]]:
    out = collections.defaultdict(list)
    for kf in data["keyframes"]:
        for s in kf["states"]:
            out[s["character"]].append(s)
    return out


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("scene", ["restaurant", "bistro"])
def test_guests_are_served_and_eat(service_works, scene, seed):
    data = make_activity(service_works[scene], seed=seed, keyframes=10)
    assert data["scene_type"] == "restaurant"
    roles = {c["id"]: c["role"] for c in data["characters"]}
    party = {c["id"]: c.get("party") for c in data["characters"]}
    runs = _runs(data)
    guests = [c for c in runs if roles[c] == "customer"]
    verbs = {c: [s["interaction"]["verb"] for s in runs[c]] for c in guests}
    # a guest brought the food eats it next
    served = 0
    for c, v in verbs.items():
        for i, x in enumerate(v):
            nxt = next((y for y in v[i + 1 :] if y != "thank"), None)
            if x == "thank" and nxt is not None:
                served += 1
                assert nxt == "eat", (c, v)
    assert served >= 3, verbs
    # an order is answered with the food within four keyframes (where the run lasts that long)
    waits = []
    for v in verbs.values():
        if "order" in v and v.index("order") + 4 < len(v):
            i = v.index("order")
            waits.append("thank" in v[i : i + 5])
    assert waits and sum(waits) >= 0.8 * len(waits), verbs
    # guests waiting talk with their party more than they phone
    present = [s for c in guests for s in runs[c] if s["pose"] != "absent"]
    assert sum(s["interaction"]["verb"] == "phone" for s in present) <= 0.12 * len(present), verbs
    # one of a party at a time on the way to the toilet and the sink
    for k in range(len(data["keyframes"])):
        away = [party[c] for c in guests if party[c] and verbs[c][k] in ("use toilet", "wash hands")]
        assert len(away) == len(set(away)), (k, away)


def _waiting_party(work: Path, order_at: int) -> dict:
    """A hand-made restaurant activity: a waiter and a guest who reads the menu at keyframe 0,
    waits (seated), and orders at ``order_at``; the waiter stands by until then; a second waiter
    serves another guest throughout (busy, not idle)."""
    from activity_worlds import world_of

    world = world_of(work)
    tables = sorted(o.name for o in world.objects.values() if o.kind == "table" and world.seats_of(o.name))
    counter = next(o.name for o in world.objects.values() if o.kind == "counter")
    seat, other = world.seats_of(tables[0])[0], world.seats_of(tables[1])[0]

    def st(c, pose, ref, verb, target=None):
        return {
            "character": c,
            "pose": pose,
            "reference": ref,
            "interaction": {"verb": verb, "target": target},
            "thought": f"{verb} at {ref}",
        }

    kfs = []
    for k in range(order_at + 3):
        if k == 0:
            guest, waiter = (
                st("character_1", "sitting", seat, "read menu"),
                st("character_0", "standing", counter, "stand by", counter),
            )
        elif k < order_at:
            guest, waiter = (
                st("character_1", "sitting", seat, "wait"),
                st("character_0", "standing", counter, "stand by", counter),
            )
        elif k == order_at:
            guest = st("character_1", "sitting", seat, "order", "character_0")
            waiter = st("character_0", "standing", tables[0], "take order", "character_1")
        elif k == order_at + 1:
            guest, waiter = (
                st("character_1", "sitting", seat, "talk", "character_3"),
                st("character_0", "standing", counter, "get", counter),
            )
        else:
            guest = st("character_1", "sitting", seat, "thank", "character_0")
            waiter = st("character_0", "standing", tables[0], "serve food", "character_1")
        busy = st("character_2", "standing", tables[1], "serve food" if k % 2 else "take order", "character_3")
        answer = st("character_3", "sitting", other, "thank" if k % 2 else "order", "character_2")
        mate = st("character_4", "sitting", world.seats_of(tables[0])[1], "talk", "character_1")
        kfs.append({"index": k, "states": [waiter, guest, busy, answer, mate]})
    return {
        "schema": "vgact.activity/1",
        "scene_type": "restaurant",
        "thought": "hand-made",
        "characters": [
            {"id": "character_0", "role": "waiter"},
            {"id": "character_1", "role": "customer", "party": "party_0", "home": seat},
            {"id": "character_2", "role": "waiter"},
            {"id": "character_3", "role": "customer", "party": "party_1", "home": other},
            {"id": "character_4", "role": "customer", "party": "party_0", "home": world.seats_of(tables[0])[1]},
        ],
        "keyframes": kfs,
    }


def test_the_story_section_flags_a_party_kept_waiting(service_works):
    """slow_service: a party waits three keyframes for its order while a waiter stands by."""
    from vgact.evaluation import Run, story
    from vgact.workdir import Workdir

    work = service_works["restaurant"]
    make_activity(work)  # (activity.json's record for the story section to read)
    for order_at, slow in ((4, 1), (1, 0)):
        io.write_json(work / "activity.json", _waiting_party(work, order_at), "activity")
        sec = story.score(Run(Workdir(work)), None)
        waits = {(w["party"], w["step"]): w["wait"] for w in sec["service_waits"]}
        assert waits[("party_0", "order")] == order_at - 1, sec["service_waits"]
        assert waits[("party_0", "served")] == 1, sec["service_waits"]
        assert sec["slow_service"] == slow, sec["details"].get("slow_service")
        if slow:
            [bad] = sec["details"]["slow_service"]
            assert bad["party"] == "party_0" and bad["step"] == "order" and bad["wait"] == 3
            assert {x["staff"] for x in bad["idle_staff"]} == {"character_0"}  # (character_2 serves all along)
    # a party kept waiting while every waiter serves others is slow, but not a slow *service*
    data = _waiting_party(work, 4)
    data["characters"] = [c for c in data["characters"] if c["id"] != "character_0"]
    for kf in data["keyframes"]:
        kf["states"] = [s for s in kf["states"] if s["character"] != "character_0"]
        for s in kf["states"]:
            if s["interaction"]["target"] == "character_0":
                s["interaction"].update(verb="wait", target=None)
    io.write_json(work / "activity.json", data, "activity")
    sec = story.score(Run(Workdir(work)), None)
    assert sec["slow_service"] == 0 and sec["max_service_wait"] >= 3, sec["service_waits"]


@pytest.mark.slow
@pytest.mark.parametrize("scene,seeds", [("restaurant", range(10)), ("barbershop", range(3)), ("clinic", range(3))])
def test_staff_serve_waiting_parties_in_turn(service_works, works, scene, seeds):
    """A party is served within two keyframes where staff are free (the slow_service check)."""
    from vgact.evaluation import Run, story
    from vgact.workdir import Workdir

    work = service_works[scene] if scene in service_works else works(scene)
    for seed in seeds:
        make_activity(work, seed=seed)
        sec = story.score(Run(Workdir(work)), None)
        assert sec["slow_service"] == 0, (seed, sec["details"]["slow_service"])
        assert sec["max_service_wait"] is not None, (seed, "no party waits for service at all")
        if scene == "restaurant":
            assert sec["max_service_wait"] <= 2, (seed, sec["service_waits"])
