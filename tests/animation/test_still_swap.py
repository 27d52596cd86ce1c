"""Still bodies a walk meets when others swap spots with it: a walk keeps the crowd's reach, not
the evaluation's, from one it passes, and a walker no timing keeps clear is sent round the bodies
it meets before the spots others come to later."""

from __future__ import annotations

import json

import numpy as np

from vgact.animation import clips as clipmod
from vgact.animation.paths import WalkGrid
from vgact.animation.plan import KEEP, STILL_REACH, Planner, Timing, build, passes_near
from vgact.evaluation.walking import still_distances, walker_distances
from vgact.scene import check_scene_data

from test_crowd import _as_json
from test_paths import _box, two_rooms
from test_still import _key


def test_a_walk_keeps_the_crowds_reach_from_one_it_passes(tmp_path):
    # one stands 0.35 m off the straight walk across room b: clear of the evaluation's 0.3 m, but
    # not of the 0.4 m the crowd's timing keeps, which no timing mends where the stander also moves
    scene = check_scene_data(two_rooms(1.2), tmp_path / "scene.json")
    planner = Planner(WalkGrid(scene), clipmod.load(), Timing())
    start, goal, body = np.array([4.6, 2.0]), np.array([7.6, 2.0]), np.array([6.1, 2.35])
    route = planner.grid.require_route(start, goal, "walker")
    assert passes_near(route.waypoints, [(body, body)], KEEP) and not passes_near(
        route.waypoints, [(body, body)], STILL_REACH
    )
    got = planner.around(route, start, goal, [(body, body, True)])
    assert not passes_near(got.waypoints, [(body, body)], KEEP)


def _galley(tmp_path):
    """A kitchen: counters along the top wall (y 3.0..4.0) and an island (x 2..6, y 1.5..2.1) below
    them: a lane 0.9 m wide, where two can pass one who stands at the counter only just."""
    data = two_rooms(None)
    data["structure"] = [s for s in data["structure"] if s["box"]["center"][0] != 4]  # one room, x 0..8
    data["rooms"] = [{"id": "a", "type": "kitchen", "polygon": [[0, 0], [8, 0], [8, 4], [0, 4]]}]
    data["objects"] = [
        {"id": 0, "category": "counter", "box": _box(4.0, 3.5, 7.0, 1.0, 0.9), "room": "a"},
        {"id": 1, "category": "counter", "box": _box(4.0, 1.8, 4.0, 0.6, 0.9), "room": "a"},
    ]
    return check_scene_data(data, tmp_path / "scene.json")


def test_two_cooks_swap_stoves_in_a_galley(tmp_path):
    # character_0 and character_1 stand at stoves side by side and go to opposite ends of the lane,
    # each past the other's stove; character_2 comes in from the east to the island opposite them.
    # Avoiding its spot as well as the other cook's leaves no way past; the one who goes second
    # passes the still cook on the island side, before character_2 gets there
    planner = Planner(WalkGrid(_galley(tmp_path)), clipmod.load(), Timing())
    up = np.pi / 2
    keys = {
        "character_0": [_key(0, (3.4, 2.72), yaw=up), _key(1, (6.7, 2.75), yaw=up)],
        "character_1": [_key(0, (4.1, 2.8), yaw=up), _key(1, (1.6, 2.6), yaw=up)],
        "character_2": [_key(0, (7.5, 1.0)), _key(1, (3.9, 2.42), yaw=-up)],
    }
    tls, _, total = build([(f"character_{i}", "cook") for i in range(3)], keys, planner)
    doc = json.loads(json.dumps(_as_json(tls, total / 1000)))
    got = still_distances(doc, 0.3)
    assert got["close_passes"] == 0, got["closest"][:2]
    near = walker_distances(doc, 0.4)["min_distance"]
    assert near is None or near >= 0.4
