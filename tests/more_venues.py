"""Box-only scenes of five more venues, tried as a new user would: a dentist's surgery, a hotel
lobby, a food court (tables and chairs before three food counters, no kitchen in the scene), a
board-game café (a coffee counter, tables of four, a shelf of games) and a tattoo studio.

``python tests/more_venues.py OUT`` writes OUT/<name>/scene.json for each.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from vgact.synth.scenes import EAST, NORTH, SOUTH, WEST, Layout  # noqa: E402
from venue_scenes import write_scenes  # noqa: E402


def dentist() -> dict:
    """A waiting room (reception desk, chairs, a coffee table) and a surgery with the dental chair."""
    L = Layout("dentist")
    L.meshed = False
    L.room("waiting", "", 0, 0, 6, 5)
    L.room("surgery", "", 6, 0, 11, 5)
    L.entrance("waiting", "S", 1.5, 1.2)
    L.door("waiting", "surgery", 2.5)
    L.put("reception_desk", "waiting", 4.5, 3.8, SOUTH, size=(1.6, 0.6, 1.0))
    L.put("office_chair", "waiting", 4.5, 4.5, SOUTH, size=(0.5, 0.5, 0.9))
    for y in (1.0, 1.8, 2.6):
        L.against("chair", "waiting", "W", y, size=(0.45, 0.45, 0.9))
    L.put("coffee_table", "waiting", 1.4, 1.8, EAST, size=(0.5, 0.9, 0.45))
    L.put("dental_chair", "surgery", 8.5, 2.5, WEST, size=(0.8, 1.9, 1.0))
    L.put("stool", "surgery", 8.5, 3.8, SOUTH, size=(0.4, 0.4, 0.5))
    L.against("cabinet", "surgery", "E", 1.2, size=(0.5, 1.2, 0.9))
    L.against("sink", "surgery", "N", 9.8, size=(0.6, 0.5, 0.9))
    return L.build()[0]


def hotel_lobby() -> dict:
    """A front desk with its computer, two lounge corners, a luggage cart, a lift."""
    L = Layout("hotel_lobby")
    L.meshed = False
    L.room("lobby", "", 0, 0, 14, 10)
    L.entrance("lobby", "S", 7.0, 2.0)
    L.put("reception_desk", "lobby", 7.0, 8.6, SOUTH, size=(4.0, 0.8, 1.1))
    L.put("computer", "lobby", 6.0, 8.6, SOUTH, size=(0.5, 0.3, 0.4))
    for x, f in ((2.0, EAST), (4.0, WEST)):
        L.put("armchair", "lobby", x, 4.0, f, size=(0.8, 0.8, 0.9))
    L.put("coffee_table", "lobby", 3.0, 4.0, NORTH, size=(0.9, 0.6, 0.45))
    L.put("sofa", "lobby", 11.0, 3.0, NORTH, size=(2.0, 0.9, 0.85))
    L.put("coffee_table", "lobby", 11.0, 4.2, NORTH, size=(1.0, 0.6, 0.45))
    L.put("luggage_cart", "lobby", 12.5, 7.5, WEST, size=(1.0, 0.6, 1.8))
    L.against("plant", "lobby", "W", 8.0, size=(0.5, 0.5, 1.5))
    L.against("elevator", "lobby", "E", 6.0, size=(0.3, 1.6, 2.2))
    return L.build()[0]


def food_court() -> dict:
    """Three food counters with tills along the back, eight tables of two; no kitchen in the scene."""
    L = Layout("food_court")
    L.meshed = False
    L.room("hall", "", 0, 0, 16, 12)
    L.entrance("hall", "S", 8.0, 2.0)
    for x in (3.0, 8.0, 13.0):
        L.put("counter", "hall", x, 10.6, SOUTH, size=(3.0, 0.8, 1.0))
        L.put("cash_register", "hall", x + 1.0, 10.6, SOUTH, size=(0.5, 0.5, 1.1))
    for x in (3.0, 6.5, 10.0, 13.0):
        for y in (4.0, 7.0):
            L.put("table", "hall", x, y, NORTH, size=(1.2, 0.8, 0.75))
            for dy, f in ((-0.7, NORTH), (0.7, SOUTH)):
                L.put("chair", "hall", x, y + dy, f, size=(0.45, 0.45, 0.9))
    L.against("trash_can", "hall", "W", 6.0, size=(0.5, 0.5, 0.9))
    return L.build()[0]


def boardgame_cafe() -> dict:
    """A coffee counter, a shelf of games, three tables of four."""
    L = Layout("boardgame_cafe")
    L.meshed = False
    L.room("cafe", "", 0, 0, 10, 8)
    L.entrance("cafe", "S", 1.5, 1.2)
    L.put("counter", "cafe", 8.0, 6.6, SOUTH, size=(2.6, 0.7, 1.0))
    L.put("coffee_machine", "cafe", 8.8, 7.0, SOUTH, size=(0.5, 0.4, 0.5))
    L.against("bookshelf", "cafe", "W", 5.0, size=(0.4, 2.0, 1.9))
    for x, y in ((3.0, 3.0), (6.0, 3.0), (3.5, 6.0)):
        L.put("table", "cafe", x, y, NORTH, size=(1.0, 1.0, 0.75))
        for dx, dy, f in ((0, -0.8, NORTH), (0, 0.8, SOUTH), (-0.8, 0, EAST), (0.8, 0, WEST)):
            L.put("chair", "cafe", x + dx, y + dy, f, size=(0.45, 0.45, 0.9))
    return L.build()[0]


def tattoo_studio() -> dict:
    """Two couches with the artist's stool beside each, a desk, a sofa to wait on, a shelf."""
    L = Layout("tattoo_studio")
    L.meshed = False
    L.room("studio", "", 0, 0, 8, 6)
    L.entrance("studio", "S", 1.5, 1.2)
    for x in (3.5, 6.0):
        L.put("massage_table", "studio", x, 4.2, NORTH, size=(0.8, 1.9, 0.7))
        L.put("stool", "studio", x + 0.8, 4.2, WEST, size=(0.4, 0.4, 0.5))
    L.put("desk", "studio", 6.5, 1.0, NORTH, size=(1.2, 0.6, 0.75))
    L.put("chair", "studio", 6.5, 0.45, NORTH, size=(0.45, 0.45, 0.9))
    L.against("sofa", "studio", "W", 2.5, size=(0.9, 1.8, 0.85))
    L.against("shelf", "studio", "N", 1.2, size=(1.4, 0.4, 1.8))
    return L.build()[0]


SCENES = {
    "dentist": dentist,
    "hotel_lobby": hotel_lobby,
    "food_court": food_court,
    "boardgame_cafe": boardgame_cafe,
    "tattoo_studio": tattoo_studio,
}


def write(folder: Path, names=None) -> list[Path]:
    """Write the scenes (all of SCENES, or ``names``) into ``folder``/<name>; return the folders."""
    return write_scenes(folder, SCENES, names)


if __name__ == "__main__":
    for p in write(Path(sys.argv[1] if len(sys.argv) > 1 else "."), sys.argv[2:] or None):
        print(p)
