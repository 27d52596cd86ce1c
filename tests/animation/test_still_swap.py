"""Still bodies a walk meets when others swap spots with it: a walker no timing keeps clear is sent
round the bodies it meets before the spots others come to later, and a waypoint set beside a still
body stands on walkable floor."""

from __future__ import annotations

import json

import numpy as np

from vgact.animation import clips as clipmod

from vgact.animation.paths import Route, WalkGrid
from vgact.animation.plan import STILL_REACH, Planner, Timing, build, detour, passes_near
from vgact.evaluation.walking import still_distances, walker_distances

from test_crowd import _as_json
from test_still import _key, kitchen
from testutil import walk_violations


def _galley(tmp_path):
    """The kitchen with an island at y 1.5..2.1: a lane 0.9 m wide, where two can pass one who
    stands at the counter only just."""
    return kitchen(tmp_path, 1.8, 0.6)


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


def test_a_waypoint_beside_a_still_body_stands_on_walkable_floor(tmp_path):
    # a walk along the galley's lane passes one standing at the island's edge of it: the waypoint
    # that goes round (on the counter's side) keeps off the counter, not on the bare floor against it
    grid = WalkGrid(_galley(tmp_path))
    body = np.array([4.0, 2.5])
    pts = detour(grid, Route(np.array([[2.5, 2.35], [5.5, 2.35]]), 3.0, 0.25), [(body, body)], STILL_REACH)
    assert pts is not None and not passes_near(pts, [(body, body)], STILL_REACH)
    stand = grid.walkable(grid.levels()[-1])
    assert all(stand[grid.cell(q)] for q in pts)
    assert walk_violations(grid.scene, pts) == []
