"""`vgact validate`: check a scene or any artifact a user edited by hand.

Beyond the schema, an artifact goes through the checks of the stage that reads it, against the
artifacts beside it in its folder (a work dir), so that what validate passes the stages accept:
a scene as ``vgact areas`` loads it (ids, rooms, meshes, limits); areas.json against scene.json
(render-views); views.json against areas.json (scene-graph); scene_graph.json against the areas
and scene (activity); activity.json against the scene graph (activity --extend); constraints.json
against the scene (place). An artifact whose neighbours are missing gets the schema check only.
"""

from __future__ import annotations

from contextvars import ContextVar
from pathlib import Path

from . import io
from .affordance import Affordances
from .errors import BadInput
from .scene import load_scene, resolve_scene_path
from .scenegraph.checks import scene_graph_errors


_PACKS: ContextVar[tuple] = ContextVar("vgact_validate_packs", default=())
"""The knowledge packs an activity.json is checked with (validate's --knowledge)."""


def run(path: Path, packs: tuple = ()) -> Path:
    """Validate ``path`` by the schema its ``"schema"`` tag names and its stage's checks (an activity
    with the knowledge ``packs``); return it."""
    _PACKS.set(tuple(packs))
    path = Path(path)
    if path.is_dir():
        path = resolve_scene_path(path)
    data = io.load_json(path)
    tag = data.get("schema") if isinstance(data, dict) else None
    if tag == "vgact.scene/1" or path.name == "scene.json":
        from .stages.areas import require_objects

        require_objects(load_scene(path))  # (as `vgact areas` loads it: a scene without objects is refused)
        return path
    if not isinstance(tag, str) or not tag.startswith("vgact.") or not tag.endswith("/1"):
        raise BadInput(
            f"{path}: $.schema: {tag!r} is not a vgact artifact tag like 'vgact.areas/1' — add the right tag"
        )
    name = tag[len("vgact.") : -len("/1")]
    try:
        io.schema(name)
    except FileNotFoundError:
        raise BadInput(f"{path}: $.schema: unknown artifact {tag!r} — see the README's artifact list") from None
    io.check(data, name, path)
    check = _MEANING.get(name)
    if check is not None:
        check(data, path)
    return path


def _beside(path: Path, name: str, schema: str):
    p = path.parent / name
    return io.read_json(p, schema) if p.is_file() else None


def _areas(data: dict, path: Path) -> None:
    scene = _beside(path, "scene.json", "scene")
    seen: dict[str, str] = {}
    for area, body in data["areas"].items():
        for name in body["objects"]:
            if name in seen:
                raise BadInput(
                    f"{path}: $.areas.{area}: {name} is also in {seen[name]} — an object belongs to one area"
                )
            seen[name] = area
    if scene is not None:
        known = {f"object_{o['id']}-{o['category']}" for o in scene["objects"]}
        for area, body in data["areas"].items():
            for name in body["objects"]:
                if name not in known:
                    raise BadInput(f"{path}: $.areas.{area}: {name} is not in scene.json — rerun 'vgact areas'")


def _views(data: dict, path: Path) -> None:
    from .scenegraph.layout import Layout

    for c in data["candidates"]:
        for kind, rel in sorted((c.get("images") or {}).items()):
            if not (path.parent / rel).is_file():
                raise BadInput(
                    f"{path}: $.candidates[{c['index']}].images.{kind}: {rel} is missing — rerun 'vgact render-views'"
                )
    areas = _beside(path, "areas.json", "areas")
    layout = Layout.from_artifacts(areas or {"areas": {}}, data)
    if areas is not None:
        stray = sorted({o for objs in layout.marks.values() for o in objs if o not in layout.area_of})
        if stray:
            raise BadInput(
                f"{path}: view marks name {stray[0]}, which no area of areas.json holds — "
                "rerun 'vgact render-views' after 'vgact areas'"
            )


def _world(path: Path, graph: dict | None = None, activity: dict | None = None):
    """The world the activity stage plans and checks in, from the artifacts beside ``path`` and
    the knowledge file the stage ran with there (its ledger entry); None without the artifacts."""
    from .activity.world import knowledge_in_use, packs_in_use, plan_world

    scene = _beside(path, "scene.json", "scene")
    areas = _beside(path, "areas.json", "areas")
    graph = graph if graph is not None else _beside(path, "scene_graph.json", "scene_graph")
    if scene is None or areas is None or graph is None:
        return None
    entry = _entry(path, "activity")
    aff = _beside(path, "affordances.json", "affordances")
    return plan_world(
        scene,
        areas,
        graph,
        knowledge_file=knowledge_in_use(entry),
        packs=_PACKS.get() or packs_in_use(entry),
        activity=activity,
        affordances=Affordances(aff) if aff is not None else None,  # the seats the stages read
    )


def _entry(path: Path, stage: str) -> dict | None:
    """``stage``'s ledger entry in the work dir holding ``path`` (None: no ledger, or it did not run)."""
    from .workdir import Workdir

    work = Workdir(path.parent)
    try:
        return work.ledger.entry(stage) if work.ledger_json.is_file() else None
    except BadInput:  # (an unreadable ledger says nothing of the settings: the built-in defaults, as evaluate does)
        return None


def _scene_graph(data: dict, path: Path) -> None:
    errors = scene_graph_errors(data)
    if errors:
        raise BadInput(f"{path}: {errors[0]} — name only areas listed in $.areas, or rerun 'vgact scene-graph'")
    _world(path, data)


def _activity(data: dict, path: Path) -> None:
    from . import limits
    from .activity.check import check_activity
    from .placement import absent

    if (path.parent / "scene.json").is_file():  # (what place refuses before placing anyone)
        limits.check_characters(
            len(data["characters"]), load_scene(path.parent / "scene.json", check_meshes=False), str(path)
        )
        absent.split(data, str(path))
    world = _world(path, activity=data)
    if world is not None:
        errors = check_activity(world, data)
        if errors:
            more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
            raise BadInput(f"{path}: {errors[0]}{more} — fix it, or make a new one with 'vgact activity WORK --force'")


def _placement(data: dict, path: Path) -> None:
    """placement.json against activity.json and the scene, by animate's own reading of the two."""
    from .animation import clips
    from .stages.animate import key_states
    from .workdir import Workdir

    activity = _beside(path, "activity.json", "activity")
    if activity is None or not (path.parent / "scene.json").is_file():
        return
    settings = (_entry(path, "animate") or {}).get("settings") or {}
    table = clips.load(settings.get("clips") or None)
    key_states(Workdir(path.parent), load_scene(path.parent / "scene.json"), activity, data, table)


def _affordances(data: dict, path: Path) -> None:
    """affordances.json against the scene beside it: every object it lists is in the scene."""
    scene = _beside(path, "scene.json", "scene")
    if scene is None:
        return
    names = {f"object_{o['id']}-{o['category']}" for o in scene["objects"]}
    stray = sorted(set(data["objects"]) - names)
    if stray:
        raise BadInput(f"{path}: $.objects: {stray[0]} is not in scene.json — drop it, or rerun 'vgact activity'")
    for name, e in data["objects"].items():  # a reach's seats: listed objects, indices of their sit points
        for seat, ix in (e.get("reach") or {}).get("from", {}).items():
            n = len(data["objects"].get(seat, {}).get("sit", {}).get("points", []))
            if any(i >= n for i in ix):
                raise BadInput(
                    f"{path}: $.objects.{name}.reach.from.{seat}: {seat} has {n} sit points, not {max(ix) + 1}"
                    " — name its points by index, or rerun 'vgact activity --force'"
                )


def _constraints(data: dict, path: Path) -> None:
    from .placement.constraints import check_constraints

    if (path.parent / "scene.json").is_file():
        check_constraints(data, load_scene(path.parent / "scene.json", check_meshes=False), str(path))


_MEANING = {
    "areas": _areas,
    "views": _views,
    "scene_graph": _scene_graph,
    "activity": _activity,
    "placement": _placement,
    "constraints": _constraints,
    "affordances": _affordances,
}
