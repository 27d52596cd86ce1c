"""Work dirs for the activity tests, made fast: real `vgact areas` on a fixture, then a scene graph
from the walking distances alone (no views rendered: scene-graph's minimum spanning tree joins the
areas through their doorways), so a test gets a fixture's scene graph in well under a second."""

from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from testutil import FIXTURES, SHARED  # noqa: E402

from vgact import io  # noqa: E402

NO_VIEWS = {
    "schema": "vgact.views/1",
    "image_size": [640, 480],
    "candidates": [],
    "selected": [],
    "view_graph": {"edges": [], "components": []},
    "uncovered": [],
}


def graph_only_work(folder: Path, name: str) -> Path:
    """WORK for fixture ``name``: areas.json by the areas stage, scene_graph.json from walks only."""
    from vgact.stages import Context, areas, scene_graph

    scene = FIXTURES / name if name in FIXTURES_NAMES else Path(name)
    work = Path(folder)
    areas.run(work, areas.AreasConfig(), Context(force=True, options={"scene": scene}))
    io.write_json(work / "views.json", NO_VIEWS, "views")
    scene_graph.run(work, scene_graph.SceneGraphConfig(), Context(force=True))
    return work


def lazy_works(root: Path):
    """Fixture name -> its :func:`graph_only_work` under ``root``, made on first use."""
    made: dict[str, Path] = {}

    def get(name: str) -> Path:
        if name not in made:
            made[name] = graph_only_work(root / name, name)
        return made[name]

    return get


def make_activity(work: Path, seed: int = 0, **kw) -> dict:
    """activity.json as the built-in reasoner writes it for ``work`` (``kw``: ActivityConfig settings)."""
    from vgact.llm import ModelConfig
    from vgact.stages import Context
    from vgact.stages import activity as stage

    [path] = stage.run(work, stage.ActivityConfig(**kw), Context(seed=seed, model=ModelConfig(), force=True))
    return io.read_json(path, "activity")


def studio_work(folder: Path) -> Path:
    """The paper's studio (tests/studio.py) with its scene graph."""
    import studio

    from vgact.stages import Context, scene_graph

    work = studio.make_work(Path(folder))
    scene_graph.run(work, scene_graph.SceneGraphConfig(), Context())
    return work


def world_of(work: Path):
    """The World the activity stage sees in ``work`` (without its entrances: nobody comes or goes),
    with its affordances.json where the activity stage has written one."""
    from vgact import affordance
    from vgact.activity.world import plan_world

    w = Path(work)
    aff = affordance.read(w / "affordances.json") if (w / "affordances.json").exists() else None
    return plan_world(
        io.read_json(w / "scene.json"),
        io.read_json(w / "areas.json"),
        io.read_json(w / "scene_graph.json"),
        affordances=aff,
    )


def procthor_scene(folder: Path) -> Path | None:
    """The real ProcTHOR house of ../shared/data, imported; None when the data is not there."""
    src = SHARED / "data" / "procthor"
    if not (src / "procthor_train_1.json").exists():
        return None
    from vgact.importers import procthor

    out = Path(folder) / "procthor_scene"
    procthor.run(src / "procthor_train_1.json", out, assets=src / "asset_boxes.json")
    return out


FIXTURES_NAMES = (
    "tiny",
    "apartment",
    "restaurant",
    "office",
    "barbershop",
    "bar",
    "clinic",
    "library",
    "classroom",
    "gym",
)
