"""Box-only scenes of five Places365 venues no fixture is (issue 26): a bowling alley, a butcher's
shop, a chemistry lab, a church and a veterinary clinic; and a workshop with a coffee corner.

``python tests/venue_scenes.py OUT`` writes OUT/<name>/scene.json for each.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from vgact.synth.scenes import EAST, NORTH, SOUTH, WEST, Layout  # noqa: E402


def bowling_alley() -> dict:
    """Four lanes along the north half, ball returns, benches behind them, a counter by the door."""
    L = Layout("bowling_alley")
    L.meshed = False
    L.room("hall", "", 0, 0, 12, 10)
    L.entrance("hall", "S", 2.0, 1.4)
    for x in (2.0, 4.5, 7.0, 9.5):
        L.put(
            "bowling_lane", "hall", x, 7.4, SOUTH, size=(1.1, 4.5, 0.1)
        )  # its front (the foul line) towards the benches
        L.put("ball_return", "hall", x + 0.9, 4.6, NORTH, size=(0.5, 0.9, 0.8))
        L.put("bench", "hall", x, 3.6, NORTH, size=(1.6, 0.5, 0.45))
    L.put("counter", "hall", 9.0, 1.0, NORTH, size=(2.4, 0.7, 1.0))
    L.put("cash_register", "hall", 10.6, 1.0, NORTH, size=(0.5, 0.5, 1.1))
    for x in (4.5, 6.0):
        L.put("table", "hall", x, 1.5, NORTH, size=(0.8, 0.8, 0.75))
        L.put("chair", "hall", x, 0.85, NORTH, size=(0.45, 0.45, 0.9))
    L.put("arcade_machine", "hall", 11.5, 3.0, WEST, size=(0.7, 0.8, 1.8))
    return L.build()[0]


def butcher() -> dict:
    """A meat counter across the shop, butcher blocks and a slicer behind it, a till, a fridge."""
    L = Layout("butcher")
    L.meshed = False
    L.room("shop", "", 0, 0, 8, 6)
    L.entrance("shop", "S", 2.0, 1.2)
    L.put("meat_counter", "shop", 3.5, 3.2, SOUTH, size=(4.0, 0.9, 1.2))
    L.put("cash_register", "shop", 6.3, 3.2, SOUTH, size=(0.6, 0.6, 1.1))
    L.against("butcher_block", "shop", "N", 2.0, size=(1.0, 0.8, 0.9))
    L.against("butcher_block", "shop", "N", 3.6, size=(1.0, 0.8, 0.9))
    L.against("meat_slicer", "shop", "N", 5.2, size=(0.6, 0.6, 1.0))
    L.against("fridge", "shop", "E", 4.6, size=(0.8, 0.7, 2.0))
    L.against("store_shelf", "shop", "W", 1.6, size=(1.6, 0.5, 1.8))
    return L.build()[0]


def chemistry_lab() -> dict:
    """Three lab benches, two fume hoods, a microscope bench, a sink, a desk by the door."""
    L = Layout("chemistry_lab")
    L.meshed = False
    L.room("lab", "", 0, 0, 10, 8)
    L.entrance("lab", "S", 1.5, 1.2)
    for y in (2.6, 4.4):
        L.put("lab_bench", "lab", 4.5, y, NORTH, size=(4.0, 0.9, 0.9))
    L.put("lab_bench", "lab", 4.5, 6.2, NORTH, size=(4.0, 0.9, 0.9))
    L.against("fume_hood", "lab", "N", 1.4, size=(1.5, 0.8, 2.2))
    L.against("fume_hood", "lab", "E", 5.5, size=(1.5, 0.8, 2.2))
    L.against("microscope", "lab", "E", 3.0, size=(0.5, 0.5, 1.3))
    L.against("sink", "lab", "W", 4.0, size=(0.8, 0.6, 0.9))
    L.put("desk", "lab", 8.2, 1.0, NORTH, size=(1.4, 0.7, 0.75))
    L.put("chair", "lab", 8.2, 0.35, NORTH, size=(0.45, 0.45, 0.9))
    L.put("stool", "lab", 3.0, 1.9, NORTH, size=(0.4, 0.4, 0.7))
    return L.build()[0]


def church() -> dict:
    """An altar at the east end, two rows of pews facing it, an organ, a candle stand by the door."""
    L = Layout("church")
    L.meshed = False
    L.room("nave", "", 0, 0, 16, 9)
    L.entrance("nave", "W", 4.5, 1.6)
    L.put("altar", "nave", 14.4, 4.5, WEST, size=(1.0, 2.2, 1.0))
    L.put("podium", "nave", 13.2, 7.0, WEST, size=(0.6, 0.6, 1.2))
    for x in (4.0, 5.5, 7.0, 8.5, 10.0):
        for y in (2.6, 6.4):
            L.put("bench", "nave", x, y, EAST, size=(2.6, 0.5, 0.45))
    L.put("organ", "nave", 13.6, 1.2, WEST, size=(1.4, 0.7, 1.5))
    L.put("candle_stand", "nave", 1.5, 7.8, EAST, size=(0.8, 0.4, 1.1))
    return L.build()[0]


def vet_clinic() -> dict:
    """A waiting room with a desk and chairs, two exam rooms with tables, kennels, a scale."""
    L = Layout("vet_clinic")
    L.meshed = False
    L.room("waiting", "", 0, 0, 6, 6)
    L.room("exam_1", "", 6, 0, 10, 3)
    L.room("exam_2", "", 6, 3, 10, 6)
    L.entrance("waiting", "S", 1.5, 1.2)
    L.door("waiting", "exam_1", 1.5)
    L.door("waiting", "exam_2", 4.5)
    L.put("reception_desk", "waiting", 4.5, 1.2, SOUTH, size=(1.6, 0.6, 1.0))
    L.put("chair", "waiting", 4.5, 0.55, NORTH, size=(0.45, 0.45, 0.9))
    for y in (2.5, 3.3, 4.1, 4.9):
        L.against("chair", "waiting", "W", y, size=(0.45, 0.45, 0.9))
    L.against("scale", "waiting", "N", 3.8, size=(0.8, 0.6, 0.1))
    for room in ("exam_1", "exam_2"):
        r = 1.5 if room == "exam_1" else 4.5
        L.put("exam_table", room, 8.0, r, NORTH, size=(1.2, 0.7, 0.9))
        L.against("pet_enclosure", room, "E", r - 0.7, size=(0.8, 0.7, 0.8))
        L.against("sink", room, "E", r + 0.7, size=(0.6, 0.5, 0.9))
    return L.build()[0]


def workshop_with_coffee() -> dict:
    """A car workshop: two lifts, tool cabinets, a workbench, a tyre rack, a reception desk, and a
    waiting corner with a coffee machine, a table and chairs (the issue's cafe that is not one)."""
    L = Layout("car_workshop")
    L.meshed = False
    L.room("shop", "", 0, 0, 12, 8)
    L.entrance("shop", "S", 2.0, 1.4)
    for x in (4.0, 8.0):
        L.put("car_lift", "shop", x, 5.5, SOUTH, size=(2.4, 4.5, 0.3))  # (driven on from the shop floor)
    for x in (2.0, 3.2):
        L.against("tool_cabinet", "shop", "N", x, size=(1.0, 0.5, 1.2))
    L.against("workbench", "shop", "E", 5.0, size=(2.0, 0.8, 0.9))
    L.against("tyre_rack", "shop", "E", 2.2, size=(1.6, 0.6, 1.8))
    L.put("reception_desk", "shop", 6.5, 1.0, NORTH, size=(1.6, 0.6, 1.0))
    L.against("coffee_machine", "shop", "W", 2.0, size=(0.5, 0.5, 1.5))
    L.put("table", "shop", 1.4, 3.4, NORTH, size=(0.8, 0.8, 0.75))
    for x in (0.8, 2.0):
        L.put("chair", "shop", x, 3.4, EAST if x < 1.4 else WEST, size=(0.45, 0.45, 0.9))
    return L.build()[0]


SCENES = {
    "bowling_alley": bowling_alley,
    "butcher": butcher,
    "chemistry_lab": chemistry_lab,
    "church": church,
    "vet_clinic": vet_clinic,
}


def write_scenes(folder: Path, makers, names=None) -> list[Path]:
    """Write the scenes ``makers`` (name -> function returning scene.json's dict) makes, all or
    ``names``, into ``folder``/<name>; return the folders (shared by the test scene modules)."""
    out = []
    for name in names or makers:
        d = Path(folder) / name
        d.mkdir(parents=True, exist_ok=True)
        (d / "scene.json").write_text(json.dumps(makers[name](), indent=1))
        out.append(d)
    return out


def write(folder: Path, names=None) -> list[Path]:
    """Write the scenes (all of SCENES, or ``names``) into ``folder``/<name>; return the folders."""
    makers = {n: SCENES.get(n) or workshop_with_coffee for n in names or SCENES}
    return write_scenes(folder, makers)


if __name__ == "__main__":
    for p in write(Path(sys.argv[1] if len(sys.argv) > 1 else "."), sys.argv[2:] or None):
        print(p)
