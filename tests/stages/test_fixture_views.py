"""areas and render-views on every fixture scene: the expectations of the issue, measured."""

from __future__ import annotations

import shutil

import networkx as nx
import pytest

from vgact import io
from vgact.stages import Context
from vgact.scene import load_scene
from vgact.stages import areas as areas_stage
from vgact.stages import render_views

from testutil import FIXTURES

ALL = ["tiny", "apartment", "restaurant", "office", "barbershop", "bar", "clinic", "classroom", "library", "gym"]


def _run_areas(name, tmp):
    work = tmp / name
    areas_stage.run(work, areas_stage.AreasConfig(), Context(options={"scene": FIXTURES / name}))
    return work, io.read_json(work / "areas.json", "areas")


@pytest.mark.parametrize("name", ALL)
def test_areas_on_fixture(name, tmp_path):
    work, areas = _run_areas(name, tmp_path)
    scene = load_scene(work)
    names = [n for a in areas["areas"].values() for n in a["objects"]]
    assert sorted(names) == sorted(o.name for o in scene.objects)  # every object in exactly one area
    assert len(names) == len(set(names))
    room_of = {o.name: o.room for o in scene.objects}
    for area, body in areas["areas"].items():
        rooms = {room_of[n] for n in body["objects"]}
        assert len(rooms) == 1, f"{area} spans rooms {rooms}"  # walls separate rooms: never one area


def test_bathrooms_are_their_own_areas(tmp_path):
    work, areas = _run_areas("apartment", tmp_path)
    scene = load_scene(work)
    room_type = {r.id: r.type for r in scene.rooms}
    room_of = {o.name: o.room for o in scene.objects}
    for area, body in areas["areas"].items():
        types = {room_type[room_of[n]] for n in body["objects"]}
        if "bathroom" in types:
            assert types == {"bathroom"}, area


def test_office_desks_split_into_several_areas(tmp_path):
    work, areas = _run_areas("office", tmp_path)
    desk_areas = [a for a, body in areas["areas"].items() if any(n.endswith("-desk") for n in body["objects"])]
    desks = sum(n.endswith("-desk") for body in areas["areas"].values() for n in body["objects"])
    assert desks >= 40 and len(desk_areas) >= 6
    assert max(sum(n.endswith("-desk") for n in areas["areas"][a]["objects"]) for a in desk_areas) <= 8


@pytest.mark.slow
@pytest.mark.parametrize("name", ALL)
def test_render_views_on_fixture(name, tmp_path):
    work, _ = _run_areas(name, tmp_path)
    cfg = render_views.RenderConfig()
    render_views.run(work, cfg, Context(seed=0))
    views = io.read_json(work / "views.json", "views")
    cover = [{m["object"] for m in c["marks"]} for c in views["candidates"]]
    coverable = set().union(*cover)
    covered = set().union(*(cover[i] for i in views["selected"]))
    assert covered == coverable  # every object some candidate shows unfiltered is covered
    listed = {u["object"] for u in views["uncovered"]}
    assert listed == {o.name for o in load_scene(work).objects} - covered
    # one connected view graph, or the leftover components listed for the MST fallback
    g = nx.Graph()
    g.add_nodes_from(views["selected"])
    g.add_edges_from((e["a"], e["b"]) for e in views["view_graph"]["edges"])
    assert sorted(sorted(c) for c in nx.connected_components(g)) == views["view_graph"]["components"]
    assert len(coverable) >= 0.6 * len(load_scene(work).objects)
    s = views["summary"]  # no more components than rooms, on every fixture
    assert s["components"] <= s["rooms"] == len(load_scene(work).rooms), s
    if name == "tiny":  # deterministic: the same views.json twice
        again = tmp_path / "again"
        shutil.copytree(work, again)
        render_views.run(again, cfg, Context(seed=0, force=True))
        assert (again / "views.json").read_bytes() == (work / "views.json").read_bytes()
