"""Activities read as stories: scripts in order (never a step before what it needs, never a
once-only step twice), other characters involved, reasons for every change, few "keeps"
thoughts; on every fixture, and the story section's figures fall when an activity breaks them."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest

from activity_worlds import FIXTURES_NAMES
from activity_worlds import make_activity as _make

from vgact import io
from vgact.evaluation import Run, story
from vgact.llm import ModelConfig
from vgact.stages import Context
from vgact.stages import activity as stage
from vgact.workdir import Workdir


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


def test_a_birthday_party_in_the_apartment(works):
    work = works("apartment")
    data = _make(work, brief="a birthday party for the kids", keyframes=10)
    assert data["scenario"]["name"] == "birthday_party" and "scenario birthday_party" in data["thought"]
    hero = data["scenario"]["celebrant"]
    assert hero and any(c["id"] == hero and c["role"] in ("son", "daughter") for c in data["characters"])
    guests = [c["id"] for c in data["characters"] if c["role"] == "guest"]
    first = {s["character"]: s for s in data["keyframes"][0]["states"]}
    assert len(guests) >= 2 and all(first[g]["interaction"]["verb"] == "arrive" for g in guests)
    assert all("entrance" in first[g]["thought"] for g in guests)
    states = [(kf["index"], s) for kf in data["keyframes"] for s in kf["states"]]
    cake = [s for _, s in states if s["interaction"]["verb"] == "bring the cake"]
    assert cake and all(s["interaction"]["target"] == hero for s in cake)
    # a gathering: three or more at one table in one keyframe
    from activity_worlds import world_of

    world = world_of(work)
    assert any(max(__import__("collections").Counter(world.anchor(s["reference"]) for s in kf["states"]
                                                      if s["pose"] == "sitting").values() or [0]) >= 3
               for kf in data["keyframes"])


def test_a_brief_that_matches_nothing_says_so(works):
    data = _make(works("tiny"), brief="zorblax quux")
    line = [x for x in data["thought"].splitlines() if x.startswith("Brief:")]
    assert len(line) == 1 and "no scenario of the knowledge base matches the brief" in line[0]


def test_a_user_on_the_sofa_gets_company(works, tmp_path):
    from vgact.stages import Context

    work = works("apartment")
    user = tmp_path / "user.json"
    io.write_json(user, {"schema": "vgact.activity_user/1", "role": "father",
                         "states": [{"index": 0, "pose": "sitting", "reference": "object_1-sofa",
                                     "interaction": {"verb": "watch tv", "target": "object_0-tv"}}]}, "activity_user")
    [path] = stage.run(work, stage.ActivityConfig(), Context(seed=0, model=ModelConfig(), force=True,
                                                                options={"user": user}))
    data = io.read_json(path, "activity")
    roles = [c["role"] for c in data["characters"]]
    assert roles.count("father") == 1 and data["characters"][0]["user"]  # the user is the father
    joined = [kf["index"] for kf in data["keyframes"][1:3] for s in kf["states"]
              if s["interaction"]["target"] == "character_0" or (s["reference"] == "object_1-sofa" and s["character"] != "character_0")]
    assert joined, "nobody joins the user on the sofa within two keyframes"
    for kf in data["keyframes"]:
        u = next(s for s in kf["states"] if s["character"] == "character_0")
        assert (u["pose"], u["reference"]) == ("sitting", "object_1-sofa")


def test_vgact_run_takes_the_activity_options(cli, tmp_path):
    from testutil import FIXTURES

    res = cli("run", "--help")
    for flag in ("--characters", "--roles", "--brief", "--user", "--keyframes", "--scene-type"):
        assert flag in res.output, flag
    from vgact import pipeline

    o = pipeline.Options(overrides={"activity": {"brief": "closing time", "keyframes": 3}})
    from vgact import stages

    cfg, ctx = pipeline.prepare(stages.get("activity") if hasattr(stages, "get") else
                                next(s for s in stages.STAGES if s.name == "activity"), FIXTURES / "tiny", o)
    assert cfg.brief == "closing time" and cfg.keyframes == 3
