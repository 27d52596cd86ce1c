"""affordances.json: what each object affords, computed once (vgact/affordance.py) and read by
the activity stage, its checks, validate, place and evaluate alike."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE / "activity"))

import afford_scenes  # noqa: E402
import room_scenes  # noqa: E402
from activity_worlds import graph_only_work, make_activity  # noqa: E402

from vgact import affordance, io  # noqa: E402
from vgact.errors import BadInput  # noqa: E402


def _work(tmp: Path, scene_folder: Path) -> Path:
    return graph_only_work(tmp / "work", str(scene_folder))


def _world(work: Path):
    from vgact.activity.world import plan_world

    return plan_world(
        io.read_json(work / "scene.json"),
        io.read_json(work / "areas.json"),
        io.read_json(work / "scene_graph.json"),
        affordances=affordance.read(work / "affordances.json"),
    )


def _site(work: Path):
    from vgact.placement import knowledge
    from vgact.placement.site import Site
    from vgact.placement.sitting import GeometricSeats
    from vgact.scene import load_scene

    scene = load_scene(work / "scene.json", check_meshes=False)
    return Site(scene, GeometricSeats(knowledge.load()), affordances=affordance.read(work / "affordances.json"))


def _place(work: Path, seed: int = 0):
    import dataclasses

    from vgact.llm import ModelConfig
    from vgact.placement.config import PlaceConfig
    from vgact.stages import Context, place

    cfg = dataclasses.replace(PlaceConfig(), plans=False, iterations=200)
    return place.run(work, cfg, Context(seed=seed, model=ModelConfig(), force=True))


def test_corner_sofa_seats_along_both_arms(tmp_path):
    """An L-shaped sofa mesh in a 2.9 x 2.5 m box: seats along the back arm, one in the corner and
    along the side arm, facing into the L; lying along the back arm; a box-only one keeps a row."""
    from vgact.placement import knowledge
    from vgact.placement.sitting import GeometricSeats
    from vgact.scene import Box, SceneObject

    mesh = afford_scenes.corner_sofa_mesh(tmp_path / "couch.obj")
    seats = GeometricSeats(knowledge.load())
    sofa = SceneObject(32, "couch", Box((0.0, 0.0, 0.4), (2.9, 2.5, 0.8), 0.0), mesh)
    spots = seats.sitting(sofa)
    back = [s for s in spots if abs(s.yaw - math.pi / 2) < 1e-6]
    side = [s for s in spots if abs(abs(s.yaw) - math.pi) < 1e-6]
    corner = [s for s in spots if abs(s.yaw - 3 * math.pi / 4) < 1e-6]
    assert (len(back), len(corner), len(side)) == (3, 1, 2), spots
    assert all(abs(s.position[1] - (-1.25 + 0.45)) < 1e-6 for s in back + corner)  # on the back arm's seat
    assert all(abs(s.position[0] - (1.45 - 0.45)) < 1e-6 for s in side + corner)  # on the side arm's seat
    assert all(s.position[1] > -0.8 for s in side)
    assert all(abs(s.position[2] - 0.4) < 1e-6 for s in spots)  # on the cushions' top
    lie = seats.lying(sofa)
    assert len(lie) == 2 and all(abs(s.position[1] + 0.8) < 1e-6 for s in lie)
    boxed = SceneObject(32, "couch", Box((0.0, 0.0, 0.4), (2.9, 2.5, 0.8), 0.0))
    assert len({round(s.position[1], 4) for s in seats.sitting(boxed)}) == 1  # no mesh: one straight row


def test_corner_flat_one_truth(tmp_path):
    """The scanned corner sofa's capacity is its reachable seat points, for activity and place
    alike; the 0.39 m trash can beside it, a box at seat height, is no seat for either."""
    work = _work(tmp_path, afford_scenes.corner_flat(tmp_path / "scene"))
    make_activity(work)
    aff = affordance.read(work / "affordances.json")
    world, site = _world(work), _site(work)
    couch, can = "object_0-couch", "object_1-trashcan"
    assert aff.capacity(couch, "sitting") == len(aff.spots(couch, "sitting")) >= 3
    assert {round(s.yaw, 3) for s in aff.spots(couch, "sitting")} >= {round(-math.pi, 3)}  # the side arm
    assert world.objects[couch].sit == site.capacity(couch, "sitting") == aff.capacity(couch, "sitting")
    assert aff.capacity(can, "sitting") == 0 and world.objects[can].sit == 0 and site.capacity(can, "sitting") == 0
    assert can not in {o.name for o in world.seats}


def test_two_metre_sofa_same_capacity(tmp_path):
    """A 2.0 m sofa between a wall and a coffee table: the activity world and place count the
    same seats (from affordances.json), and they are what place's own estimator finds reachable."""
    from vgact.placement import knowledge
    from vgact.placement.site import Site
    from vgact.placement.sitting import GeometricSeats
    from vgact.scene import load_scene

    folder = tmp_path / "scene"
    io.write_json(folder / "scene.json", room_scenes.l_flat(), "scene")
    work = _work(tmp_path, folder)
    make_activity(work)
    sofa = "object_0-sofa"
    own = Site(load_scene(work / "scene.json"), GeometricSeats(knowledge.load()))  # no affordances.json
    hips = [s for s in own.sitting(sofa) if own.floor_penalty([s.position[:2]])[0] <= affordance.APPROACH]
    assert _world(work).objects[sofa].sit == _site(work).capacity(sofa, "sitting") == len(hips) >= 1


def _hand_lower(work: Path, name: str, capacity: int) -> None:
    path = work / "affordances.json"
    data = json.loads(path.read_text())
    data["objects"][name]["sit"]["capacity"] = capacity
    path.write_text(json.dumps(data, indent=1))


def test_hand_edited_capacity_is_honoured(tmp_path, capsys):
    """A capacity lowered by hand in affordances.json: the activity stage keeps the file and plans
    with it, validate checks with it, place refuses what exceeds it, and place is stale."""
    from vgact import validate
    from vgact.workdir import Workdir

    work = _work(tmp_path, afford_scenes.write_townhouse(tmp_path / "scene"))
    make_activity(work)
    _place(work)
    beds = [n for n, e in affordance.read(work / "affordances.json").objects.items() if e["kind"] == "bed"]
    for b in beds:
        _hand_lower(work, b, 0)
    ledger = Workdir(work).ledger
    assert ledger.status("place").state == ledger.status("activity").state == "stale"  # vgact run replans
    for seed in (0, 1, 2):
        from vgact.llm import ModelConfig
        from vgact.stages import Context, activity

        activity.run(work, activity.ActivityConfig(), Context(seed=seed, model=ModelConfig()))
        assert "hand-edited" in capsys.readouterr().err
        act = io.read_json(work / "activity.json")
        sat = [s for kf in act["keyframes"] for s in kf["states"] if s["reference"] in beds and s["pose"] == "sitting"]
        assert not sat, sat
        assert all(affordance.read(work / "affordances.json").capacity(b, "sitting") == 0 for b in beds)
    _place(work)  # what activity planned, place accepts
    act = io.read_json(work / "activity.json")
    st = act["keyframes"][0]["states"][0]
    st.update(reference=beds[0], pose="sitting")
    st["interaction"]["target"] = None
    (work / "activity.json").write_text(json.dumps(act, indent=1))
    with pytest.raises(BadInput, match="which has no seat"):
        _place(work)
    with pytest.raises(BadInput, match="no seat|sits on"):
        validate.run(work / "activity.json")


def test_validate_affordances_names_scene_objects(tmp_path):
    """vgact validate checks affordances.json against the scene beside it."""
    from vgact import validate

    work = _work(tmp_path, afford_scenes.write_townhouse(tmp_path / "scene"))
    make_activity(work)
    assert validate.run(work / "affordances.json") == work / "affordances.json"
    data = json.loads((work / "affordances.json").read_text())
    data["objects"]["object_99-sofa"] = data["objects"]["object_0-sofa"]
    (work / "affordances.json").write_text(json.dumps(data))
    with pytest.raises(BadInput, match="object_99-sofa is not in scene.json"):
        validate.run(work / "affordances.json")


def test_long_sofa_box_turned_sideways():
    """A scan's sofa box deeper than wide (0.9 x 2.0 m): seats along its length, one per hip
    once the two facings are folded (affordances.json), not one across its 0.9 m."""
    from vgact.placement import knowledge
    from vgact.placement.sitting import GeometricSeats
    from vgact.scene import Box, SceneObject

    sofa = SceneObject(5, "sofa", Box((0.0, 0.0, 0.4), (0.9, 2.0, 0.8), 0.0))
    spots = GeometricSeats(knowledge.load()).sitting(sofa)
    hips = affordance._one_per_hip(spots)
    assert len(hips) == 3 and len(spots) == 6
    assert sorted(round(s.position[1], 2) for s in hips) == [-0.55, 0.0, 0.55]


def test_a_step_out_into_a_pocket_is_no_way_out(tmp_path):
    """The corridor's first bed: a chair cuts its west side off the rest of the floor (a 0.9 m²
    pocket of the walk grid). affordances.json keeps none of the bed's spots that step out into
    the pocket, and every spot it keeps steps out onto the walk grid's main component, the one
    animate walks on."""
    from vgact.placement.site import main_labels, step_out, walk_components

    folder = tmp_path / "corridor"
    folder.mkdir()
    io.write_json(folder / "scene.json", room_scenes.corridor(), "scene")
    work = _work(tmp_path, folder)
    make_activity(work)
    site = _site(work)
    walk = site.walk_grid()
    labels, area = walk_components(walk)
    main = main_labels(walk)
    assert len(main) == 1 and sorted(area[1:])[0] < 1.0  # the room's main floor and the pocket
    bed = affordance.read(work / "affordances.json").objects["object_1-bed"]
    assert bed["sit"]["points"] and bed["lie"]["points"]
    for key, pose in (("sit", "sitting"), ("lie", "lying")):
        for s in site.affordances.spots("object_1-bed", pose):
            p = step_out(walk, s.position[:2], s.yaw if key == "sit" else None, "object_1-bed", frozenset(range(1, 99)))
            assert p is not None and int(labels[walk.cell(p)]) in main, (pose, s.position)
            assert p[0] > 1.0  # (the pocket is the bed's west side, x < 0.8)


def test_validate_affordances_reach_names_sit_points(tmp_path):
    """A hand-edited reach naming a seat point that is not there is one line naming it."""
    from vgact import validate

    work = _work(tmp_path, afford_scenes.write_townhouse(tmp_path / "scene"))
    make_activity(work)
    data = json.loads((work / "affordances.json").read_text())
    name, e = next((n, e) for n, e in data["objects"].items() if e.get("reach", {}).get("from"))
    seat = next(iter(e["reach"]["from"]))
    e["reach"]["from"][seat] = [99]
    (work / "affordances.json").write_text(json.dumps(data))
    with pytest.raises(BadInput, match=f"reach.from.{seat}: {seat} has"):
        validate.run(work / "affordances.json")


def test_a_standing_use_place_cannot_serve_is_not_planned(tmp_path):
    """The clinic's coffee machine and counter face the wall: no free floor lies within make
    coffee's D on their front side. affordances.json says so (``in_reach`` false) and the
    activity world refuses the verb there, so the reasoner never plans a coffee place must miss."""
    work = _work(tmp_path, HERE.parent / "fixtures" / "clinic")
    data = make_activity(work)
    aff = affordance.read(work / "affordances.json")
    assert aff.out_of_reach("object_29-coffee_machine") == {"make coffee"}
    assert "clean" not in aff.out_of_reach("object_28-counter")  # (no front wanted: the counter's side will do)
    world = _world(work)
    assert world.unmet("make coffee", "object_29-coffee_machine") is not None
    states = [s for kf in data["keyframes"] for s in kf["states"]]
    assert not [s for s in states if s["reference"] == "object_29-coffee_machine"]
