"""Still characters are obstacles: a walk goes round one who stands or sits still, and the
evaluation's still-character measure catches a walk that does not."""

from __future__ import annotations

import json

import numpy as np

from vgact.animation import clips as clipmod
from vgact.animation.crowd import unseen_waits
from vgact.animation.paths import WalkGrid
from vgact.animation.plan import Move, Planner, Timing, build
from vgact.animation.timeline import KeyState
from vgact.evaluation.walking import still_distances, walker_distances
from vgact.scene import check_scene_data

from test_crowd import _as_json
from test_paths import _box, two_rooms


def _key(k, xy, pose="standing", yaw=0.0):
    return KeyState(
        k, pose, np.array([xy[0], xy[1], 0.0]), yaw, 0.0, "object_0-table", "wait", None, "stand_idle", "table"
    )


def _doc(tmp_path, still_reach: bool):
    # one walks across room b (x 4..8, empty) past one who stands still on its line
    scene = check_scene_data(two_rooms(1.2), tmp_path / "scene.json")
    planner = Planner(WalkGrid(scene), clipmod.load(), Timing(still_reach=still_reach))
    keys = {
        "character_0": [_key(0, (4.6, 2.0)), _key(1, (7.6, 2.0))],
        "character_1": [_key(k, (6.1, 2.0), "standing", -np.pi / 2) for k in range(2)],
    }
    tls, _, total = build([("character_0", "walker"), ("character_1", "stander")], keys, planner)
    return json.loads(json.dumps(_as_json(tls, total / 1000)))


def test_a_walk_goes_round_a_character_standing_still(tmp_path):
    got = still_distances(_doc(tmp_path, True), 0.3)
    assert got["close_passes"] == 0 and got["min_distance"] >= 0.3


def test_the_measure_breaks_on_a_walk_through_a_still_character(tmp_path):
    got = still_distances(_doc(tmp_path, False), 0.3)  # the planner told to ignore still bodies
    assert got["close_passes"] == 1 and got["pairs"] == 1 and got["min_distance"] < 0.05


def test_a_seated_character_reaches_forward_over_its_thighs():
    walk = {"move": "walk", "kind": "move", "start": 0.0, "end": 4.0, "waypoints": [[0.0, 0.4], [4.0, 0.4]]}
    seated = {
        "kind": "hold",
        "pose": "sitting",
        "start": 0.0,
        "end": 4.0,
        "position": [2.0, 0.0, 0.45],
        "body_yaw": float(np.pi / 2),
    }  # facing the walk: the knees reach to y = 0.44
    doc = {
        "characters": [
            {"character": "character_0", "timeline": [walk]},
            {"character": "character_1", "timeline": [seated]},
        ]
    }
    got = still_distances(doc, 0.3)
    assert got["close_passes"] == 1 and got["min_distance"] < 0.05
    seated["body_yaw"] = float(-np.pi / 2)  # facing away: 0.4 m from the walk
    assert still_distances(doc, 0.3)["close_passes"] == 0


def test_waits_at_the_entrance_are_out_of_sight():
    walk, wait = Move("walk", 1.0, None, None, {}, {}), Move("wait", 1.0, None, None, {}, {})
    assert unseen_waits([wait, walk, wait], True, False) == [True, False, False]
    assert unseen_waits([wait, walk, wait], False, True) == [False, False, True]
    assert unseen_waits([wait, walk, wait], False, False) == [False, False, False]
    hidden = {
        "move": "wait",
        "kind": "move",
        "start": 0.0,
        "end": 4.0,
        "unseen": True,
        "from": {"position": [2.0, 0.4, 0.0]},
        "to": {"position": [2.0, 0.4, 0.0]},
    }
    walker = {"move": "walk", "kind": "move", "start": 0.0, "end": 4.0, "waypoints": [[0.0, 0.4], [4.0, 0.4]]}
    doc = {
        "characters": [
            {"character": "character_0", "timeline": [walker]},
            {"character": "character_1", "timeline": [hidden]},
        ]
    }
    assert still_distances(doc, 0.3)["close_passes"] == 0
    hidden.pop("unseen")
    assert still_distances(doc, 0.3)["close_passes"] == 1


def kitchen(tmp_path, island_y: float, island_depth: float):
    """A kitchen: counters along the top wall (y 3.0..4.0, x 0.5..7.5) and an island (x 2..6) at
    ``island_y``, ``island_depth`` deep, below them: the lane between is as wide as that leaves."""
    data = two_rooms(None)
    data["structure"] = [s for s in data["structure"] if s["box"]["center"][0] != 4]  # one room, x 0..8
    data["rooms"] = [{"id": "a", "type": "kitchen", "polygon": [[0, 0], [8, 0], [8, 4], [0, 4]]}]
    data["objects"] = [
        {"id": 0, "category": "counter", "box": _box(4.0, 3.5, 7.0, 1.0, 0.9), "room": "a"},
        {"id": 1, "category": "counter", "box": _box(4.0, island_y, 4.0, island_depth, 0.9), "room": "a"},
    ]
    return check_scene_data(data, tmp_path / "scene.json")


def _lane(tmp_path):
    """The kitchen with an island at y 1.5..2.4: a lane 0.6 m wide, where nobody passes one who stands in it."""
    return kitchen(tmp_path, 1.95, 0.9)


def test_a_walker_takes_another_lane_round_one_who_arrives_in_its_way(tmp_path):
    # character_0 moves along the lane from its east end to its west end; character_1 comes from the
    # south-west to the spot character_0 leaves: the short way up the west side and along the lane
    # meets character_0 standing at its goal (or walking towards it), the long way round the island's
    # east end passes the spot beside its goal that character_2 comes to from the east (before it
    # is there): with everyone's spots as obstacles no way is left, and only timing kept them apart
    planner = Planner(WalkGrid(_lane(tmp_path)), clipmod.load(), Timing())
    keys = {
        "character_0": [_key(0, (4.6, 2.7), yaw=np.pi / 2), _key(1, (2.4, 2.7), yaw=np.pi / 2)],
        "character_1": [_key(0, (1.0, 0.6)), _key(1, (4.6, 2.7), yaw=np.pi / 2)],
        "character_2": [_key(0, (7.5, 0.6)), _key(1, (5.2, 2.7), yaw=np.pi / 2)],
    }
    tls, _, total = build([(f"character_{i}", "cook") for i in range(3)], keys, planner)
    doc = json.loads(json.dumps(_as_json(tls, total / 1000)))
    got = still_distances(doc, 0.3)
    assert got["close_passes"] == 0, got["closest"][:2]
    walk = next(e for e in doc["characters"][1]["timeline"] if e.get("move") == "walk")
    assert max(p[0] for p in walk["waypoints"]) > 6.0  # round the island's east end
    near = walker_distances(doc, 0.4)["min_distance"]
    assert near is None or near >= 0.4
