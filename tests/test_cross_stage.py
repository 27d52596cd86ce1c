"""No stage refuses another stage's output (issue 27): on every fixture, the ProcTHOR house, the
scan-like scenes of tests/scans.py, the box-only scenes of tests/room_scenes.py,
tests/venue_scenes.py and tests/afford_scenes.py and generated box-only rooms (vgact.synth.variants),
on seeds 0-9, what the activity stage plans `vgact validate`, place and animate accept. The
stages read their seats from one affordances.json (vgact/affordance.py). The full grid is slow;
a fast subset runs two box-only homes on two seeds."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE / "activity"))

import afford_scenes  # noqa: E402
import room_scenes  # noqa: E402
from activity_worlds import FIXTURES_NAMES, graph_only_work, procthor_scene  # noqa: E402
from stage_chain import chain  # noqa: E402

from vgact import io  # noqa: E402

SEEDS = tuple(range(10))
ROOMS = ("corridor", "l_flat", "small_bedroom", "suite", "open_l", "bistro")
VARIANTS = (0, 1, 2, 3)


def _scene(name: str, folder: Path) -> Path | None:
    """The scene folder of test scene ``name`` written under ``folder`` (None: its data is missing)."""
    folder.mkdir(parents=True, exist_ok=True)
    kind, _, which = name.partition(":")
    if kind == "fixture":
        return HERE.parent / "fixtures" / which
    if kind == "procthor":
        return procthor_scene(folder)
    if kind == "scan":
        import scans

        from vgact.importers import scannet

        return scannet.run(getattr(scans, which)(folder / "src"), folder / "scene")
    if kind == "afford":
        return afford_scenes.write_townhouse(folder) if which == "townhouse" else afford_scenes.corner_flat(folder)
    if kind == "room":
        io.write_json(folder / "scene.json", getattr(room_scenes, which)(), "scene")
        return folder
    if kind == "venue":
        import venue_scenes

        [path] = venue_scenes.write(folder, [which])
        return path
    if kind == "variant":
        from vgact.synth import variants

        io.write_json(folder / "scene.json", variants.variant(int(which)), "scene")
        return folder
    raise KeyError(name)


def _venues() -> list[str]:
    import venue_scenes

    return [f"venue:{n}" for n in venue_scenes.SCENES]


SCENES = (
    [f"fixture:{n}" for n in FIXTURES_NAMES]
    + ["procthor:house", "scan:split_scan", "scan:cluttered_scan", "afford:townhouse", "afford:corner_flat"]
    + [f"room:{n}" for n in ROOMS]
    + _venues()
    + [f"variant:{k}" for k in VARIANTS]
)


def _refusals(name: str, tmp: Path, seeds, iterations: int | None = None) -> list[str]:
    src = _scene(name, tmp / "src")
    if src is None:
        pytest.skip(f"{name}: its data is not here")
    work = graph_only_work(tmp / "work", str(src))
    out = []
    for seed in seeds:
        why = chain(work, seed, iterations)
        if why is not None:
            out.append(f"{name} seed {seed}: {why}")
    return out


@pytest.mark.parametrize("name", ["afford:townhouse", "afford:corner_flat"])
def test_no_stage_refuses_fast(name, tmp_path):
    """Two box-only homes whose sofas the stages used to count apart, on two seeds."""
    assert _refusals(name, tmp_path, (0, 3), iterations=200) == []


@pytest.mark.slow
@pytest.mark.parametrize("name", SCENES)
def test_no_stage_refuses(name, tmp_path):
    """Every scene, seeds 0-9: activity, validate, place and animate accept what came before."""
    assert _refusals(name, tmp_path, SEEDS) == []
