"""Small box-only scene variants, drawn from a seed: many cheap, different scenes for batches.

``variant(seed)`` is one room (a living room, bedroom, study or dining room, 4-7 m by 3.8-5.5 m)
with an entrance and 5-9 objects placed by the fixture DSL's rules (backs to walls, seats at
their tables, free floor in front of what people use, checked by ``layout_problems``), without
meshes: every object is its box. Sizes and positions are rounded to centimetres so that the
same seed gives the same bytes on every machine.

    python -m vgact.synth.variants OUT 50 [--first 0]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from .. import io
from .scenes import NORTH, SOUTH, Layout, layout_problems

KINDS = ("living_room", "bedroom", "study", "dining_room")


def _c(v: float) -> float:
    return round(float(v), 2)


def _living(L: Layout, w: float, d: float, rng) -> None:
    sofa = L.against("sofa", "room", "S", _c(rng.uniform(1.3, w - 2.3)))
    L.against("tv", "room", "N", sofa.center[0])
    L.put("tea_table", "room", sofa.center[0], _c(sofa.center[1] + 1.35), SOUTH)
    if rng.random() < 0.7:
        L.against("bookshelf", "room", "W", _c(rng.uniform(1.2, d - 1.2)))
    if rng.random() < 0.6:
        L.against("armchair", "room", "E", _c(rng.uniform(1.8, d - 0.8)))
    L.put("lamp", "room", 0.35, _c(d - 0.35))


def _bedroom(L: Layout, w: float, d: float, rng) -> None:
    L.against("bed", "room", "N", _c(rng.uniform(1.0, w - 1.0)), size=(1.4, 2.0, 1.0))
    L.against("wardrobe", "room", "S", _c(rng.uniform(0.8, w - 2.2)))
    desk = L.against("desk", "room", "W", _c(rng.uniform(1.0, d - 2.4)), size=(1.0, 0.55, 0.75))
    L.seat(desk)
    if rng.random() < 0.5:
        L.put("plant", "room", _c(w - 0.35), 0.35)


def _study(L: Layout, w: float, d: float, rng) -> None:
    for k in range(int(rng.integers(1, 3))):
        desk = L.against("desk", "room", "N", _c(1.0 + k * 1.6 + rng.uniform(0, 0.3)), size=(1.2, 0.6, 0.75))
        L.seat(desk)
        L.on("computer", desk)
    L.against("bookshelf", "room", "W", _c(rng.uniform(1.0, d - 1.8)))
    L.against("cabinet", "room", "S", _c(rng.uniform(0.8, w - 2.2)))


def _dining(L: Layout, w: float, d: float, rng) -> None:
    table = L.put("table", "room", _c(w / 2 + rng.uniform(-0.4, 0.4)), _c(d / 2 + 0.2), NORTH, size=(1.4, 0.8, 0.75))
    L.seats(table, ("front", "back"), (-0.35, 0.35))
    L.against("cabinet", "room", "N", _c(rng.uniform(0.8, w - 0.8)))


def variant(seed: int, name: str | None = None) -> dict:
    """The scene.json data of variant ``seed`` (box-only, one room)."""
    for tries in range(50):
        rng = np.random.default_rng([seed, tries])
        kind = KINDS[int(rng.integers(len(KINDS)))]
        w, d = _c(rng.uniform(4.0, 7.0)), _c(rng.uniform(3.8, 5.5))
        L = Layout(name or f"variant_{seed:03d}")
        L.room("room", kind, 0.0, 0.0, w, d)
        L.entrance("room", "S", _c(w - 0.75), 1.0)
        try:
            {"living_room": _living, "bedroom": _bedroom, "study": _study, "dining_room": _dining}[kind](L, w, d, rng)
        except ValueError:
            continue
        data, _ = L.build()
        for obj in data["objects"]:
            del obj["mesh"]
        data["source"] = {"generator": "vgact.synth.variants", "seed": seed}
        if not layout_problems(data):
            return data
    raise RuntimeError(f"variant {seed}: no valid layout in 50 draws")


def write(out: Path, count: int, first: int = 0) -> list[Path]:
    """Write variants ``first`` .. ``first + count - 1`` as OUT/variant_NNN/scene.json."""
    paths = []
    for seed in range(first, first + count):
        paths.append(io.write_json(Path(out) / f"variant_{seed:03d}" / "scene.json", variant(seed), "scene"))
    return paths


def main(argv: list[str] | None = None) -> int:
    """Command line: write COUNT variants into OUT."""
    import argparse

    ap = argparse.ArgumentParser(prog="python -m vgact.synth.variants", description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("count", type=int)
    ap.add_argument("--first", type=int, default=0)
    args = ap.parse_args(argv)
    for p in write(args.out, args.count, args.first):
        print(p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
