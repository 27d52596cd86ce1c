"""Activities read as stories: scripts in order (never a step before what it needs, never a
once-only step twice), other characters involved, reasons for every change, few "keeps"
thoughts; on every fixture, and the story section's figures fall when an activity breaks them."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest

from activity_worlds import FIXTURES_NAMES, graph_only_work

from vgact import io
from vgact.evaluation import Run, story
from vgact.llm import ModelConfig
from vgact.stages import Context
from vgact.stages import activity as stage
from vgact.workdir import Workdir


@pytest.fixture(scope="module")
def works(tmp_path_factory):
    root = tmp_path_factory.mktemp("story")
    made = {}

    def get(name):
        if name not in made:
            made[name] = graph_only_work(root / name, name)
        return made[name]

    return get


def _make(work, **kw):
    [path] = stage.run(work, stage.ActivityConfig(**kw), Context(seed=0, model=ModelConfig(), force=True))
    return io.read_json(path, "activity")


@pytest.mark.parametrize("name", FIXTURES_NAMES)
def test_every_fixture_tells_a_story(works, name):
    work = works(name)
    _make(work)
    sec = story.score(Run(Workdir(work)), None)
    assert sec["precondition_violations"] == 0 and sec["repeated_steps"] == 0, sec["details"]
    assert sec["interplay"] >= 0.3, sec
    assert sec["keeps_share"] <= 0.2 and sec["reasoned_changes"] >= 0.9, sec


def test_the_restaurant_follows_its_script(works):
    work = works("restaurant")
    data = _make(work, keyframes=12)
    verbs = {}
    for kf in data["keyframes"]:
        for s in kf["states"]:
            verbs.setdefault(s["character"], []).append(s["interaction"]["verb"])
    served = [c for c, v in verbs.items() if "thank" in v]
    assert served, "nobody is served in 12 keyframes"
    for c, v in verbs.items():
        if "order" in v and "read menu" not in v[: v.index("order")]:
            assert v.index("order") == 0 or v[0] in ("eat", "thank"), (c, v)  # (mid-script at the start)
        if "read menu" in v and "eat" in v[: v.index("read menu")]:
            raise AssertionError(f"{c} reads the menu after eating: {v}")


def test_the_story_section_counts_what_breaks_it(works):
    work = works("restaurant")
    data = _make(work)
    run = lambda: story.score(Run(Workdir(work)), None)  # noqa: E731
    good = run()
    cust = next(c["id"] for c in data["characters"] if c["role"] == "customer")
    bad = copy.deepcopy(data)
    states = [s for kf in bad["keyframes"] for s in kf["states"] if s["character"] == cust]
    states[0]["interaction"].update(verb="phone", target=None)
    states[1]["interaction"].update(verb="eat", target=None)  # a meal nobody served
    states[2]["interaction"].update(verb="phone", target=None)
    states[3]["interaction"].update(verb="pay at counter", target=None)
    states[4]["interaction"].update(verb="phone", target=None)
    states[5]["interaction"].update(verb="pay at counter", target=None)  # paying twice
    io.write_json(Path(work) / "activity.json", bad, "activity")
    sec = run()
    assert sec["precondition_violations"] >= 1 and sec["repeated_steps"] >= 1, sec
    assert any(v["problem"] == "eat before served" for v in sec["details"]["violations"])
    alone = copy.deepcopy(data)
    for kf in alone["keyframes"]:
        for s in kf["states"]:
            s["interaction"]["target"] = None if str(s["interaction"]["target"]).startswith("character_") else \
                s["interaction"]["target"]
            s["thought"] = "keeps " + s["thought"]
    for c in alone["characters"]:
        c.pop("party", None)
    io.write_json(Path(work) / "activity.json", alone, "activity")
    sec = run()
    assert sec["interplay"] < good["interplay"] and sec["interplay"] == 0.0
    assert sec["keeps_share"] == 1.0
