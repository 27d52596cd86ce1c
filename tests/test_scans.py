"""Scans end to end: ScanNet-format rooms with holes, clutter, one-instance walls, a tilted axis
alignment and a floor split in two (tests/scans.py) go through import, place and animate."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

from vgact import floorplan, io
from vgact.importers import scannet
from vgact.placement import knowledge
from vgact.placement.config import PlaceConfig
from vgact.placement.site import Site
from vgact.placement.sitting import GeometricSeats
from vgact.scene import load_scene

sys.path.insert(0, str(Path(__file__).resolve().parent))

import scans  # noqa: E402


@pytest.fixture(scope="module")
def split(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("split")
    return scannet.run(scans.split_scan(tmp / "src"), tmp / "scene")


@pytest.fixture(scope="module")
def cluttered(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("cluttered")
    return scannet.run(scans.cluttered_scan(tmp / "src"), tmp / "scene")


def _site(scene_json):
    return Site(load_scene(scene_json), GeometricSeats(knowledge.load()))


def test_one_wall_instance_blocks_only_its_surface(cluttered):
    """Every wall of the room is one scanned instance; its bounding box covers the room, its
    surface does not: the room's middle is free floor."""
    scene = load_scene(cluttered)
    grid = floorplan.build(scene)
    free = grid.inside & ~grid.blocked
    assert free.sum() * grid.resolution**2 > 12.0
    wall = next(s for s in scene.structure if s.kind == "wall")
    assert wall.box.size[0] > 5.5 and wall.box.size[1] > 4.5  # the box would have blocked it all


def test_scanned_floor_holes_filled_unscanned_corner_not_walkable(cluttered):
    scene = load_scene(cluttered)
    grid = floorplan.build(scene)
    # the importer's frame is the aligned one: holes are where tests/scans.py cut them
    for x, y in [(-0.9, -0.4), (1.0, 0.9), (-0.1, 1.6)]:  # 0.2 m scanner gaps: floor
        r, c = grid.to_cell(np.array([[x, y]]))[0]
        assert grid.inside[r, c], (x, y)
    for x, y in [(2.5, -1.8), (2.8, -1.2)]:  # the corner never scanned: not floor
        r, c = grid.to_cell(np.array([[x, y]]))[0]
        assert not grid.inside[r, c], (x, y)


def test_split_floor_has_two_components(split):
    site = _site(split)
    comps = site.components()
    assert len(comps) == 2, comps


def _activity():
    def st(c, pose, ref, verb, target=None):
        return {
            "character": f"character_{c}",
            "pose": pose,
            "reference": ref,
            "interaction": {"verb": verb, "target": target},
            "thought": "",
        }

    # west of the counters: sofa, coffee table, armchair; east: chairs, table, bed
    return {
        "schema": "vgact.activity/1",
        "characters": [{"id": "character_0", "role": "host"}, {"id": "character_1", "role": "guest"}],
        "keyframes": [
            {
                "index": 1,
                "states": [
                    st(0, "sitting", "object_5-sofa", "watch", "object_8-tv"),
                    st(1, "sitting", "object_10-chair", "eat", "object_9-table"),
                ],
            },
            {
                "index": 2,
                "states": [
                    st(0, "lying", "object_12-bed", "sleep"),
                    st(1, "standing", "object_6-coffee_table", "pick up", "object_6-coffee_table"),
                ],
            },
            {
                "index": 3,
                "states": [
                    st(0, "standing", "object_9-table", "wipe", "object_9-table"),
                    st(1, "sitting", "object_7-armchair", "read"),
                ],
            },
        ],
    }


def test_place_keeps_everyone_reachable_on_a_split_floor(split, tmp_path, cli):
    """Regression: place used to put characters on both sides of a split floor, and animate then
    found no walk. Now everyone stays on one walkable component, what lies apart is rerouted and
    said, and every walk is found."""
    work = tmp_path / "work"
    r = cli("areas", split.parent, "-o", work)
    assert r.exit_code == 0, r.output
    io.write_json(work / "activity.json", _activity(), "activity")
    r = cli("place", work)
    assert r.exit_code == 0, r.output
    assert "unreachable" in r.output  # stderr is mixed into the runner's output
    placement = json.loads((work / "placement.json").read_text())
    site = _site(work / "scene.json")
    homes = set()
    for kf in placement["keyframes"]:
        for c in kf["characters"]:
            xy = np.array([c["position"][:2]])
            if c["pose"] == "standing":
                assert site.floor_penalty(xy)[0] <= 0.05, c
            homes.add(int(site.component_of(xy)[0]))
    assert len(homes) == 1
    warnings = [w for kf in placement["keyframes"] for w in kf["warnings"]]
    assert any("unreachable" in w and "object_12-bed" in w for w in warnings), warnings
    r = cli("animate", work, "--no-video")
    assert r.exit_code == 0, r.output
    anim = json.loads((work / "animation.json").read_text())
    assert anim["stats"]["walks"] >= 2, "the characters change places, so they walk"


@pytest.mark.slow
@pytest.mark.parametrize("which", ["split", "cluttered"])
def test_scans_run_end_to_end(which, split, cluttered, tmp_path, cli):
    """`vgact run` on each scan: it finishes, every walk is found, nobody overlaps, every
    satisfiable constraint is met."""
    scene = {"split": split, "cluttered": cluttered}[which]
    work = tmp_path / "work"
    config = tmp_path / "fast.toml"
    config.write_text("[animate]\nvideo = false\n")
    r = cli("run", scene.parent, "-o", work, "--config", config)
    assert r.exit_code == 0, r.output
    s = json.loads((work / "report.json").read_text())["summary"]
    assert s["animation.collision_free"] == 1.0 and s["animation.continuity"] == 1.0, s
    assert s["placement.character_overlaps"] == 0 and s["placement.furniture_overlaps"] == 0, s
    placement = json.loads((work / "placement.json").read_text())
    for kf in placement["keyframes"]:  # a constraint left unmet is one of a state place reported unreachable
        rerouted = {w.split()[2] for w in kf["warnings"] if "is unreachable" in w}
        unmet = {
            c["character"]
            for c in kf["characters"]
            for row in c["constraints"]
            if row["value"] >= PlaceConfig().satisfied
        }
        assert unmet <= rerouted, (kf["index"], unmet, kf["warnings"])
    anim = json.loads((work / "animation.json").read_text())
    assert anim["stats"]["walks"] >= 1


# --- issue 27: a scan like a real one (tests/scans.py home_scan), bad scans --------------------


@pytest.fixture(scope="module")
def home(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("home")
    return scannet.run(scans.home_scan(tmp / "src"), tmp / "scene")


def _free_at(grid, x, y) -> bool:
    r, c = grid.to_cell(np.array([[x, y]]))[0]
    return bool(grid.inside[r, c] and not grid.blocked[r, c])


def test_obstacles_are_the_meshes_cross_sections_not_their_boxes(home):
    """Stray triangles inflate every segment's box; what blocks is the surface between ankle and
    head height: the corner inside the L sofa, the floor between the bed and the curtain, and the
    floor round the noisy coffee table are free."""
    scene = load_scene(home)
    grid = floorplan.build(scene)
    by = {o.category: o for o in scene.objects}
    couch = by["couch"]
    cells = floorplan.object_cells(scene, couch, grid)
    assert len(cells[0]) < 0.6 * len(grid.rasterise(couch.box.footprint())[0])
    assert _free_at(grid, -1.6, -0.25)  # in the L's corner: inside its box
    assert _free_at(grid, 2.58, 1.2)  # between the bed and the east wall, where the curtain hangs
    assert not _free_at(grid, 1.6, 1.45) and not _free_at(grid, -1.95, 0.65)  # on the bed, on the sofa
    assert not grid.inside[tuple(grid.to_cell(np.array([[-2.6, 2.1]]))[0])]  # the corner never scanned


@pytest.mark.parametrize("label", ["pillow", "towel", "curtain", "clothes", "bag"])
def test_resting_hanging_and_soft_things_block_nothing(home, label):
    scene = load_scene(home)
    grid = floorplan.build(scene)
    for o in scene.objects:
        if o.category == label:
            assert len(floorplan.object_cells(scene, o, grid)[0]) == 0, o.name


def test_evaluate_measures_overlaps_against_the_same_cells(home):
    from vgact.evaluation.placement import Obstacles

    obstacles = Obstacles(load_scene(home))
    gaps = dict(zip(obstacles.names + obstacles.cell_names, obstacles.gaps(np.array([-1.6, -0.25]))))
    assert gaps["object_2-couch"] > 0.15 and "object_7-pillow" not in gaps


def test_place_keeps_only_seats_animate_can_step_out_of(home):
    from vgact.placement.site import step_out

    site = _site(home)
    site.restrict(next(iter(site.components())))
    walk = site.walk_grid()
    for o in site.scene.objects:
        for s in site.sitting(o.name):
            assert step_out(walk, s.position[:2], s.yaw, o.name) is not None, o.name
        for s in site.lying(o.name):
            assert step_out(walk, s.position[:2], None, o.name) is not None, o.name


def test_walk_grid_defaults_are_animates():
    from vgact.placement import site
    from vgact.stages.animate import AnimateConfig

    assert (site.WALK_RESOLUTION, site.WALK_CLEARANCE) == (AnimateConfig().grid_resolution, AnimateConfig().clearance)


@pytest.mark.parametrize(
    "how, words",
    [
        ("no_floor", "no instance labelled floor has faces"),
        ("giant", "one segment holds 100% of the scan's vertices"),
    ],
)
def test_bad_scans_are_one_line_errors_and_write_nothing(tmp_path, how, words):
    from vgact.errors import BadInput

    src = scans.bad_scan(tmp_path / "src", how)
    with pytest.raises(BadInput) as e:
        scannet.run(src, tmp_path / "scene")
    assert words in str(e.value) and "\n" not in str(e.value)
    assert not (tmp_path / "scene").exists() and not list(tmp_path.glob(".scene.import-*"))


def test_bad_scan_cli_exit_2(cli, tmp_path):
    r = cli("import", "scannet", scans.bad_scan(tmp_path / "src", "no_floor"), "-o", tmp_path / "scene")
    assert r.exit_code == 2 and "labelled floor" in r.output


def test_thousands_of_tiny_instances_are_skipped_and_said(tmp_path, caplog):
    src = scans.bad_scan(tmp_path / "src", "tiny")
    with caplog.at_level("WARNING"):
        scene = load_scene(scannet.run(src, tmp_path / "scene"))
    assert sorted(o.category for o in scene.objects) == ["chair", "sofa", "table"]
    assert scene.data["source"]["skipped_instances"] == 5000
    said = [r.getMessage() for r in caplog.records if "skipped" in r.getMessage()]
    assert len(said) == 1 and "5000 instances" in said[0], said


def test_labels_nobody_knows_are_imported_and_named(tmp_path, caplog):
    src = scans.bad_scan(tmp_path / "src", "unknown")
    with caplog.at_level("WARNING"):
        scene = load_scene(scannet.run(src, tmp_path / "scene"))
    assert len(scene.objects) == 3
    said = [r.getMessage() for r in caplog.records if "does not know" in r.getMessage()]
    assert len(said) == 1 and "zorbl thing 0" in said[0] and "--missing" in said[0], said


def _run_summary(work: Path) -> dict:
    return json.loads((work / "report.json").read_text())["summary"]


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(10))
def test_home_scan_runs_on_every_seed(home, seed, tmp_path, cli):
    """Issue 27's acceptance on the scan-like room: `vgact run` finishes with at least two
    characters, no overlaps, collision-free walks, placement satisfied >= 0.95."""
    config = tmp_path / "fast.toml"
    config.write_text("[animate]\nvideo = false\n")
    r = cli("run", home.parent, "-o", tmp_path / "work", "--seed", seed, "--config", config)
    assert r.exit_code == 0, r.output
    s = _run_summary(tmp_path / "work")
    act = json.loads((tmp_path / "work" / "activity.json").read_text())
    assert len(act["characters"]) >= 2
    assert s["placement.character_overlaps"] == 0 and s["placement.furniture_overlaps"] == 0, s
    assert s["animation.collision_free"] in (1.0, None), s  # None: nobody walks
    assert s["placement.satisfied"] >= 0.95, s


def test_partners_too_far_apart_for_their_talk_stand_up(home):
    """A talk between a sleeper on the bed and one lying on the couch across the room cannot be
    met: the one addressed stands at the bed instead, and place says so."""
    from vgact.placement.reach import keep_reachable

    def st(c, pose, ref, verb, target):
        return {"character": c, "pose": pose, "reference": ref, "interaction": {"verb": verb, "target": target}}

    activity = {
        "keyframes": [
            {
                "index": 0,
                "states": [
                    st("character_0", "lying", "object_6-bed", "talk", "character_1"),
                    st("character_1", "lying", "object_2-couch", "rest", "object_2-couch"),
                ],
            }
        ]
    }
    out, notes = keep_reachable(activity, _site(home), 1.0)
    moved = out["keyframes"][0]["states"][1]
    assert (moved["pose"], moved["reference"], moved["interaction"]["target"]) == ("standing", "object_6-bed", None)
    assert len(notes) == 1 and "character_1 lying at object_2-couch is unreachable from character_0" in notes[0]
    assert activity["keyframes"][0]["states"][1]["pose"] == "lying"  # the given activity is left as it was


def test_a_table_is_used_only_from_seats_in_its_reach(home, tmp_path):
    """affordances.json gives the home scan's table its reach: its two chairs, not the corner
    couch whose box comes near it (issue 27: seed 3 seated two there to eat, out of place's
    reach). The activity's seats of the table are those; place moves two eaters a hand-made plan
    puts on the couch to the chairs, and one more stands at the table."""
    from vgact import affordance
    from vgact.activity import knowledge as activity_kb
    from vgact.placement.reach import keep_users_in_reach

    scene = load_scene(home)
    aff = affordance.Affordances(affordance.compute(scene, activity_kb.load(), knowledge.load()))
    table = "object_17-table"
    assert aff.reach_from(table) == {"object_18-chair": [0], "object_19-chair": [0]}
    assert aff.objects[table]["reach"]["D"] == 0.45  # (write's D: the least of the table's verbs')
    sys.path.insert(0, str(Path(__file__).resolve().parent / "activity"))
    from activity_worlds import graph_only_work, make_activity

    work = graph_only_work(tmp_path / "work", str(home.parent))
    make_activity(work)
    from vgact.activity.world import plan_world

    world = plan_world(
        *(io.read_json(work / n) for n in ("scene.json", "areas.json", "scene_graph.json")),
        affordances=affordance.read(work / "affordances.json"),
    )
    assert sorted(world.seats_of(table)) == ["object_18-chair", "object_19-chair"]
    eat = {"verb": "eat", "target": table}
    states = [
        {"character": f"character_{i}", "pose": "sitting", "reference": "object_2-couch", "interaction": dict(eat)}
        for i in range(3)
    ]
    activity = {"keyframes": [{"index": 0, "states": states}]}
    site = Site(scene, GeometricSeats(knowledge.load()), affordances=aff)
    notes = keep_users_in_reach(activity, site)
    got = sorted((st["pose"], st["reference"]) for st in states)
    assert got == [("sitting", "object_18-chair"), ("sitting", "object_19-chair"), ("standing", table)], got
    assert len(notes) == 3 and all("object_17-table out of reach" in n for n in notes), notes
