"""What stands on or in what: the one support finder of vgact.

An object *rests on* another (its support) when its centre lies over the other's footprint
(grown by :data:`MARGIN`), the other's footprint is larger, and either its bottom is within
``tol`` of the other's top (a cup on a table) or its bottom lies inside the other's height, above
the other's bottom (a book in a shelf; a laptop whose box sinks into a bed's). Among several
such objects its direct support is one it rests on the top of before one it only sinks into (a
vase on a table, not in the chair pushed under it), then the highest (ties: the first in the
given order); following direct supports to an object that rests
on nothing gives its root support (a cup on a book on a shelf: the shelf).

Candidate pairs come from a k-d tree over the footprint centres, so the cost grows with the pairs
that touch, not with all pairs. Everything works on plain :class:`~vgact.scene.Box` lists, so the
areas stage (root supports: an object joins its support's area), the fixture generator's layout
rules (direct supports, checked to stand exactly on them) and the plans (which objects carry
something) all ask the same question the same way.
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np
from scipy.spatial import cKDTree

from .scene import Box, Scene

TOLERANCE = 0.06  # metres: a box whose bottom is within this of another's top rests on it
MARGIN = 0.02  # metres: the support's footprint grown by this still holds the centre


def direct_supports(boxes: Sequence[Box], tol: float = TOLERANCE) -> dict[int, int]:
    """Index -> index of the box it rests on or in directly, for every box that rests on one."""
    if len(boxes) < 2:
        return {}
    centre = np.array([b.center for b in boxes], float)
    size = np.array([b.size for b in boxes], float)
    yaw = np.array([b.yaw for b in boxes], float)
    areas = size[:, 0] * size[:, 1]
    bottom, top = centre[:, 2] - size[:, 2] / 2, centre[:, 2] + size[:, 2] / 2
    reach = 0.5 * np.hypot(size[:, 0], size[:, 1]) + 0.05
    near = cKDTree(centre[:, :2]).query_ball_point(centre[:, :2], r=reach)
    j = np.repeat(np.arange(len(boxes)), [len(x) for x in near])
    i = np.concatenate([np.asarray(x, int) for x in near]) if len(j) else np.zeros(0, int)
    keep = (i != j) & (areas[j] > areas[i])
    i, j = i[keep], j[keep]
    d = centre[i, :2] - centre[j, :2]
    c, s = np.cos(yaw[j]), np.sin(yaw[j])
    loc_x, loc_y = d[:, 0] * c + d[:, 1] * s, -d[:, 0] * s + d[:, 1] * c  # i's centre in j's frame
    inside_xy = (np.abs(loc_x) <= size[j, 0] / 2 + MARGIN) & (np.abs(loc_y) <= size[j, 1] / 2 + MARGIN)
    on_top = np.abs(bottom[i] - top[j]) <= tol
    # its bottom inside the other's height: a book in a shelf, a laptop sunk into a bed's box,
    # a sink set into a counter (imported boxes overlap where the meshes only touch)
    within = (bottom[i] > bottom[j] + tol) & (bottom[i] <= top[j] + tol)
    ok = inside_xy & (on_top | within)
    i, j, rests = i[ok], j[ok], on_top[ok]
    # per box: a support it rests on (before one it only sinks into: a vase on a table, not in
    # the chair pushed under it), then the highest, ties: the first in order
    order = np.lexsort((j, -top[j], ~rests, i))
    support: dict[int, int] = {}
    for a, b in zip(i[order].tolist(), j[order].tolist()):
        support.setdefault(a, b)
    return dict(sorted(support.items()))


def root_supports(direct: Mapping[int, int]) -> dict[int, int]:
    """The direct supports with every chain (a cup on a book on a shelf) followed to its end."""
    out = {}
    for a, b in direct.items():
        seen = {a}
        while b in direct and b not in seen:
            seen.add(b)
            b = direct[b]
        out[a] = b
    return dict(sorted(out.items()))


def supports_by_id(objects: Sequence[dict], tol: float = TOLERANCE) -> dict[int, int]:
    """For scene.json objects (dicts with ``id`` and ``box``): id -> the id of its direct support."""
    direct = direct_supports([Box.from_json(o["box"]) for o in objects], tol)
    return {objects[a]["id"]: objects[b]["id"] for a, b in direct.items()}


def find_supports(scene: Scene, tol: float = TOLERANCE) -> dict[int, int]:
    """Object index -> index of its root support, for every object of ``scene`` that rests on another."""
    return root_supports(direct_supports([o.box for o in scene.objects], tol))
