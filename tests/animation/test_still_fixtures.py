"""On the restaurant and the office, seeds 0-9: no walker passes within 0.3 m of a character who
stands, sits or lies still, and no two walkers come within 0.4 m of each other. The scene is
viewed once per fixture; each seed runs the activity and place stages and the animate stage's
own planning (key states, walks, the crowd schedule: everything animation.json's timelines come
from, without the pictures)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from typer.testing import CliRunner

from vgact.cli import app

FIXTURES = Path(__file__).resolve().parents[2] / "fixtures"
SEEDS = range(10)


def _ok(*args):
    r = CliRunner().invoke(app, [str(a) for a in args])
    assert r.exit_code == 0, r.output


@pytest.fixture(scope="module")
def viewed(tmp_path_factory):
    """Per fixture, a work dir through scene-graph (made on first use)."""
    made: dict[str, Path] = {}

    def get(name: str) -> Path:
        if name not in made:
            work = tmp_path_factory.mktemp(f"{name}-viewed")
            _ok("areas", FIXTURES / name, "-o", work)
            _ok("render-views", work)
            _ok("scene-graph", work)
            made[name] = work
        return made[name]

    return get


def _timelines_doc(work: Path) -> dict:
    from vgact.animation import clips as clipmod
    from vgact.scene import load_scene
    from vgact.stages import animate
    from vgact.workdir import Workdir

    w = Workdir(work)
    scene = load_scene(w.scene_json)
    cfg = animate.AnimateConfig()
    table = clipmod.load(None, [])
    activity, placement = json.loads(w.activity_json.read_text()), json.loads(w.placement_json.read_text())
    chars, per = animate.key_states(w, scene, activity, placement, table)
    _, tls, _, duration = animate.build_timelines(scene, chars, per, cfg, table)
    return json.loads(
        json.dumps(
            {
                "duration": duration,
                "characters": [
                    {"character": tl.character, "timeline": [s.to_json() for s in tl.segments]} for tl in tls
                ],
            }
        )
    )


@pytest.mark.slow
@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("name", ["restaurant", "office"])
def test_walkers_keep_off_still_characters_and_each_other(viewed, tmp_path, name, seed):
    from vgact.evaluation.walking import still_distances, walker_distances

    work = tmp_path / "work"
    shutil.copytree(viewed(name), work)
    _ok("activity", work, "--seed", seed)
    _ok("place", work, "--seed", seed)
    doc = _timelines_doc(work)
    near = walker_distances(doc, 0.4)
    assert near["min_distance"] is None or near["min_distance"] >= 0.4, near["closest"][:3]
    still = still_distances(doc, 0.3)
    assert still["close_passes"] == 0, still["closest"][:3]
