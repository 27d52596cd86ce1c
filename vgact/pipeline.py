"""`vgact run SCENE -o WORK`: every stage in order, each skipped when its artifact is up to date.

Stages exchange nothing in memory: each one reads its inputs from the work dir, exactly as when
run by hand. A stage is up to date when its ``<stage>.config.json`` exists, every input it
recorded still has the recorded hash, its outputs exist, and the options ``vgact run`` would
pass it now are the ones it last passed (kept in WORK/run.json). So a rerun with nothing changed
redoes nothing, a changed input (a hand-edited activity.json) redoes the stages after it, and
``--from STAGE`` redoes that stage and everything after it.
"""

from __future__ import annotations

import hashlib
import json
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from . import __version__, io
from .errors import BadInput
from .workdir import Workdir


@dataclass(frozen=True)
class Options:
    """What `vgact run` passes to the stages."""

    seed: int = 0
    config: Path | None = None
    model: str | None = None
    no_images: bool = False
    cache: str | None = None
    stage_options: dict = field(default_factory=dict)  # per stage: extra keyword options



def fingerprint(stage: "Stage", o: Options) -> str:
    """A hash of what ``stage`` would be run with: its resolved settings, seed, model options."""
    blob = json.dumps({"version": __version__, "stage": stage.name, "settings": stage.settings(o),
                       "extra": o.stage_options.get(stage.name, {})}, sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()


def _cfg(module: str, cls: str):
    def settings(o: Options) -> dict:
        import importlib

        from .config import as_dict, load

        return as_dict(load(getattr(importlib.import_module(module), cls), o.config))

    return settings


def _with_seed(settings):
    return lambda o: {"config": settings(o), "seed": o.seed}


def _with_model(settings):
    return lambda o: {"config": settings(o), "seed": o.seed, "model": _model_cfg(o).resolved(), "cache": o.cache}


def _areas(scene: Path, work: Path, o: Options, force: bool) -> list[Path]:
    from .config import load
    from .stages import areas

    return areas.run(scene, work, load(areas.AreasConfig, o.config), force=force)


def _render_views(scene: Path, work: Path, o: Options, force: bool) -> list[Path]:
    from .config import load
    from .stages import render_views

    return render_views.run(work, load(render_views.RenderConfig, o.config), seed=o.seed, force=force)


def _model_cfg(o: Options):
    from .llm.config import model_config

    return model_config(o.config, model=o.model, images=False if o.no_images else None, cache=o.cache)


def _scene_graph(scene: Path, work: Path, o: Options, force: bool) -> list[Path]:
    from .config import load
    from .stages import scene_graph

    out = scene_graph.run(work, _model_cfg(o), seed=o.seed, force=force,
                          graph=load(scene_graph.SceneGraphConfig, o.config))
    return out if isinstance(out, list) else [out]


def _evaluate(scene: Path, work: Path, o: Options, force: bool) -> list[Path]:
    from .config import load
    from .stages import evaluate

    return [evaluate.run(work, load(evaluate.EvaluateConfig, o.config), force=force)]


def _evaluate_settings(o: Options) -> dict:
    # which stages the pipeline has: a stage that lands makes the report rescore its new artifact
    return {"config": _cfg("vgact.stages.evaluate", "EvaluateConfig")(o), "stages": stage_names()}


def _activity(scene: Path, work: Path, o: Options, force: bool) -> list[Path]:
    from .config import load
    from .stages import activity

    return [activity.run(work, _model_cfg(o), load(activity.ActivityConfig, o.config), seed=o.seed, force=force)]


def _place(scene: Path, work: Path, o: Options, force: bool) -> list[Path]:
    from .config import load
    from .stages import place

    return place.run(work, load(place.PlaceConfig, o.config), seed=o.seed, force=force, model=_model_cfg(o))


def _animate(scene: Path, work: Path, o: Options, force: bool) -> list[Path]:
    from .config import load
    from .stages import animate

    return animate.run(work, load(animate.AnimateConfig, o.config), force=force)


@dataclass(frozen=True)
class Stage:
    name: str
    run: Callable[[Path, Path, Options, bool], list[Path]]
    settings: Callable[[Options], dict]  # what the stage's output depends on besides its input files


STAGES: list[Stage] = [
    Stage("areas", _areas, _cfg("vgact.stages.areas", "AreasConfig")),
    Stage("render-views", _render_views, _with_seed(_cfg("vgact.stages.render_views", "RenderConfig"))),
    Stage("scene-graph", _scene_graph, _with_model(_cfg("vgact.stages.scene_graph", "SceneGraphConfig"))),
    Stage("activity", _activity, _with_model(_cfg("vgact.stages.activity", "ActivityConfig"))),
    Stage("place", _place, _with_model(_cfg("vgact.stages.place", "PlaceConfig"))),
    Stage("animate", _animate, _cfg("vgact.stages.animate", "AnimateConfig")),
    Stage("evaluate", _evaluate, _evaluate_settings),  # last: scores whatever the stages before it made
]


def stage_names() -> list[str]:
    return [s.name for s in STAGES]


def _state_path(work: Workdir) -> Path:
    return work.root / "run.json"


def _load_state(work: Workdir) -> dict:
    p = _state_path(work)
    if not p.exists():
        return {}
    try:
        data = io.read_json(p)
    except BadInput:
        return {}
    return data.get("stages", {}) if isinstance(data, dict) else {}


def is_fresh(work: Workdir, stage: str, fingerprint: str, state: dict) -> bool:
    """True when ``stage``'s recorded run still holds and its options match this run's."""
    return state.get(stage) == fingerprint and work.recorded_run_holds(stage)


def _made_from(work: Workdir, scene: Path) -> bool:
    """Whether the work dir's areas were made from ``scene``: a work dir reused for another scene
    (same settings, the first scene unchanged) is not up to date for it."""
    from .scene import resolve_scene_path

    try:
        path = resolve_scene_path(Path(scene))
        rec = io.read_json(work.stage_config("areas"), "stage_config")
    except BadInput:
        return False
    return work.rel(path) in rec["inputs"] or path.resolve() == work.scene_json.resolve()


def fingerprints(options: Options) -> dict[str, str]:
    """Every stage's fingerprint for ``options`` (they do not depend on the scene)."""
    return {s.name: fingerprint(s, options) for s in STAGES}


def stale_stages(scene: Path, work_dir: Path, options: Options | None, fps: dict[str, str] | None = None) -> list[str]:
    """The stages `vgact run SCENE -o WORK` would run now with ``options`` (or their precomputed
    ``fps``, see :func:`fingerprints`); an empty list: the run is up to date."""
    fps = fps if fps is not None else fingerprints(options)
    work = Workdir(work_dir)
    state = _load_state(work)
    return [s.name for k, s in enumerate(STAGES)
            if not is_fresh(work, s.name, fps[s.name], state) or (k == 0 and not _made_from(work, scene))]


def run(scene: Path, work_dir: Path, options: Options, from_stage: str | None = None,
        log: Callable[[str], None] | None = None) -> list[Path]:
    """Run every stage in order on ``work_dir``; return the paths the last stage wrote."""
    names = stage_names()
    if from_stage is not None and from_stage not in names:
        raise BadInput(f"--from {from_stage}: no such stage — use one of {', '.join(names)}")
    log = log or (lambda msg: print(msg, file=sys.stderr))
    work = Workdir(work_dir)
    state = _load_state(work)
    redo = from_stage is not None
    start = names.index(from_stage) if from_stage else 0
    written: list[Path] = []
    timings = {}
    for k, stage in enumerate(STAGES):
        fp = fingerprint(stage, options)
        forced = redo and k >= start
        if not forced and is_fresh(work, stage.name, fp, state) and (k > 0 or _made_from(work, scene)):
            log(f"{stage.name}: up to date, skipped")
            continue
        t0 = time.perf_counter()
        log(f"{stage.name}: running")
        written = stage.run(Path(scene), work.root, options, forced)
        timings[stage.name] = round(time.perf_counter() - t0, 3)
        log(f"{stage.name}: done in {timings[stage.name]:.1f} s")
        state[stage.name] = fp
        io.write_json(_state_path(work), {"schema": "vgact.run/1", "stages": state, "last_timings": timings}, "run")
    return written
