"""Walled test scenes without room polygons, unlike the fixtures: a long corridor with rooms off
it, an L-shaped flat, a crowded small bedroom. Walls are boxes with gaps for doorways."""

from __future__ import annotations

import math


def box(cx, cy, sx, sy, sz, z0=0.0, yaw=0.0) -> dict:
    """A scene box from its footprint centre, size and bottom height."""
    return {"center": [cx, cy, z0 + sz / 2], "size": [sx, sy, sz], "yaw": yaw}


def wall_x(x0, x1, y, gaps=(), t=0.1) -> list[dict]:
    """Wall boxes along y = const from x0 to x1, leaving each (a, b) of ``gaps`` open."""
    return _run(x0, x1, gaps, lambda a, b: box((a + b) / 2, y, b - a, t, 2.6))


def wall_y(y0, y1, x, gaps=(), t=0.1) -> list[dict]:
    """Wall boxes along x = const from y0 to y1, leaving each (a, b) of ``gaps`` open."""
    return _run(y0, y1, gaps, lambda a, b: box(x, (a + b) / 2, t, b - a, 2.6))


def _run(lo, hi, gaps, make) -> list[dict]:
    out, at = [], lo
    for a, b in sorted(gaps) + [(hi, hi)]:
        if a - at > 1e-6:
            out.append(make(at, a))
        at = b
    return out


def _scene(name, walls, floors, objects, doors=()) -> dict:
    structure = [{"kind": "floor", "box": box(cx, cy, sx, sy, 0.02, -0.02)} for cx, cy, sx, sy in floors]
    structure += [{"kind": "wall", "box": b} for b in walls]
    structure += [{"kind": "door", "box": d} for d in doors]
    objs = [{"id": i, "category": c, "box": b} for i, (c, b) in enumerate(objects)]
    return {"schema": "vgact.scene/1", "name": name, "source": {"generator": "tests"}, "objects": objs,
            "structure": structure}


def corridor(rooms: int = 4) -> dict:
    """A 1.6 m wide corridor (y 0..1.6) ``rooms`` x 3 m long, with a 3 x 3 m room off its north
    side every 3 m, each through a 0.9 m doorway; no door structures, no room polygons."""
    length = 3.0 * rooms
    walls = wall_x(0, length, 0) + wall_y(0, 4.6, 0) + wall_y(0, 4.6, length) + wall_x(0, length, 4.6)
    walls += wall_x(0, length, 1.6, gaps=[(3 * k + 1.0, 3 * k + 1.9) for k in range(rooms)])
    walls += [b for k in range(1, rooms) for b in wall_y(1.6, 4.6, 3.0 * k)]
    objects = [("bench", box(length / 2, 0.3, 1.6, 0.4, 0.45))]
    kinds = [("bed", (1.4, 2.0, 0.6)), ("desk", (1.2, 0.6, 0.75)), ("sofa", (1.8, 0.9, 0.85)), ("wardrobe", (1.0, 0.6, 2.0))]
    for k in range(rooms):
        cat, (sx, sy, sz) = kinds[k % len(kinds)]
        objects.append((cat, box(3 * k + 1.5, 4.55 - sy / 2 - 0.05, sx, sy, sz, yaw=math.pi)))
        objects.append(("chair", box(3 * k + 0.45, 2.3, 0.45, 0.5, 0.9, yaw=-math.pi / 2)))
    return _scene("corridor", walls, [(length / 2, 2.3, length, 4.6)], objects)


def l_flat() -> dict:
    """An L-shaped flat: a 6 x 3 m living room (y 0..3), a 3 x 3 m kitchen north of its west half
    through a 1.0 m doorway, a 2 x 1.5 m bathroom east of the kitchen through a 0.8 m door (a
    door structure); the rest of the north-east quarter is not floor."""
    walls = wall_x(0, 6, 0) + wall_y(0, 3, 6) + wall_x(3, 6, 3) + wall_y(0, 6, 0) + wall_x(0, 3, 6)
    walls += wall_x(0, 3, 3, gaps=[(1.0, 2.0)]) + wall_y(3, 4.5, 3, gaps=[(3.35, 4.15)]) + wall_y(4.5, 6, 3)
    walls += wall_y(3, 4.5, 5) + wall_x(3, 5, 4.5)
    objects = [("sofa", box(3.0, 0.5, 2.0, 0.9, 0.85)), ("coffee_table", box(3.0, 1.6, 1.0, 0.6, 0.45)),
               ("tv", box(5.8, 1.5, 0.3, 1.2, 1.1, yaw=math.pi)), ("armchair", box(0.6, 1.2, 0.85, 0.8, 0.85)),
               ("fridge", box(0.45, 5.5, 0.7, 0.7, 1.8)), ("counter", box(1.6, 5.65, 1.6, 0.6, 0.9)),
               ("dining_table", box(1.8, 4.2, 1.0, 0.8, 0.75)), ("toilet", box(4.55, 3.5, 0.7, 0.5, 0.8)),
               ("sink", box(4.0, 4.25, 0.5, 0.4, 0.9))]
    doors = [box(3.0, 3.75, 0.1, 0.8, 2.1)]
    return _scene("l-flat", walls, [(3, 1.5, 6, 3), (1.5, 4.5, 3, 3), (4.0, 3.75, 2, 1.5)], objects, doors)


def small_bedroom() -> dict:
    """A 3 x 3 m bedroom with four pieces of furniture: no floor is 0.35 m from all of them."""
    walls = wall_x(0, 3, 0) + wall_x(0, 3, 3) + wall_y(0, 3, 0) + wall_y(0, 3, 3)
    objects = [("bed", box(1.0, 1.6, 1.4, 2.0, 0.6)), ("nightstand", box(2.0, 2.4, 0.4, 0.4, 0.5)),
               ("wardrobe", box(2.6, 0.4, 0.8, 0.5, 1.8, yaw=math.pi)), ("chair", box(2.5, 1.5, 0.45, 0.45, 0.9, yaw=math.pi / 2))]
    s = _scene("small-bedroom", walls, [(1.5, 1.5, 3, 3)], objects)
    for o in s["objects"]:
        o["room"] = "bedroom"
    s["rooms"] = [{"id": "bedroom", "type": "bedroom", "polygon": [[0, 0], [3, 0], [3, 3], [0, 3]]}]
    return s
