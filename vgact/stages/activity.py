"""`vgact activity WORK`: Task II of the paper, the characters and their keyframes.

Reads scene_graph.json, areas.json, scene.json (and views.json for a model's pictures); asks the
model layer in chunks of ``keyframes_per_query`` keyframes, each query carrying the activity so
far; writes activity.json. The built-in reasoner (vgact/activity/reasoner.py, knowledge base in
vgact/knowledge/) and any OpenAI-compatible model answer the same task and pass the same checks
(vgact/activity/check.py); a model's invalid answer is sent back with its errors by the layer.

``--user FILE`` fixes a user avatar's states (character_0) and the others respond; ``--extend N``
appends N keyframes to the activity.json there, conditioned on it (a hand-edited one too, once it
passes the checks).
"""

from __future__ import annotations

import random
from dataclasses import dataclass
from pathlib import Path

from .. import affordance, io, limits, llm, packs
from ..activity import cast as castmod
from ..activity import clock as clockmod
from ..activity import knowledge, task
from ..activity.check import check_activity, state_key
from ..activity.reasoner import Reasoner, summary
from ..activity.user import UserPlan, load_user
from ..activity.world import World, plan_world
from ..errors import BadInput
from ..llm.config import with_model
from ..llm.fallback import FALLS_BACK, FallbackBackend, reason_of
from ..scene import load_scene
from ..workdir import Workdir
from . import Context

STAGE = "activity"
VIEWS = ("first", "every", "none")


@dataclass(frozen=True)
class ActivityConfig:
    """How many keyframes and characters, and how the activity is asked for."""

    keyframes: int = 8
    """Keyframes of a new activity (--keyframes)."""
    keyframes_per_query: int = 4
    """Keyframes asked for per model query; each query carries the activity so far (the paper: fewer per
    query keep long activities consistent)."""
    characters: int = 0
    """Characters besides a user avatar; 0: as many as the scene's scale gives (its seats, beds, desks)."""
    roles: str = ""
    """Roles, comma-separated, 'name:N' for N of them ("chef,waiter:2,customer"); empty: the scene type's."""
    brief: str = ""
    """Free text for the model ("a busy Friday dinner"); the built-in reasoner reads counts, busy/quiet and
    named activities from it."""
    scene_type: str = ""
    """A venue of the knowledge base (`vgact knowledge` lists them: home, restaurant, clinic, library, ...);
    empty: inferred from the objects and rooms."""
    max_change_share: float = 0.5
    """Built-in reasoner: at most this share of the characters changes of its own accord between two keyframes."""
    views: str = "first"
    """Which queries carry the Set-of-Mark views: 'first', 'every' or 'none' (the scene graph alone)."""
    history: int = 0
    """Earlier keyframes sent with each query; 0: all of them."""
    knowledge: str = ""
    """A knowledge pack (a TOML file, or a folder of them) merged into the built-in knowledge base by
    entry, before any --knowledge pack (see docs/packs.md)."""

    def check(self) -> None:
        """Raise BadInput for a value out of range."""
        if self.keyframes < 1:
            raise BadInput(f"[activity] keyframes must be at least 1, got {self.keyframes}")
        if self.keyframes_per_query < 1:
            raise BadInput(f"[activity] keyframes_per_query must be at least 1, got {self.keyframes_per_query}")
        if self.characters < 0:
            raise BadInput(f"[activity] characters must not be negative, got {self.characters} (0: from the scene)")
        if not 0.0 < self.max_change_share <= 1.0:
            raise BadInput(f"[activity] max_change_share must be in (0, 1], got {self.max_change_share}")
        if self.views not in VIEWS:
            raise BadInput(f"[activity] views = {self.views!r} is not one of {', '.join(VIEWS)}")
        if self.history < 0:
            raise BadInput(f"[activity] history must not be negative, got {self.history}")
        castmod.parse_roles(self.roles)


def _chunks(indices: list[int], k: int) -> list[list[int]]:
    return [indices[i : i + k] for i in range(0, len(indices), k)]


def _with_paths(world: World, keyframes: list[dict], before: dict[str, dict]) -> list[dict]:
    """Keyframes with ``path`` (the areas walked) on every state whose reference changed."""
    prev = dict(before)
    out = []
    for kf in keyframes:
        states = []
        for s in kf["states"]:
            s = {k: v for k, v in s.items() if k != "path" and not (k == "entrance" and v is None)}
            p = prev.get(s["character"])
            if p is not None and p["reference"] != s["reference"] and p["reference"] and s["reference"]:
                a0, a1 = world.objects[p["reference"]].area, world.objects[s["reference"]].area
                walk = world.walk_in(s["thought"], a0, a1) if a0 != a1 else [a0]
                s["path"] = walk or world.area_path(a0, a1) or [a0, a1]
            states.append(s)
            prev[s["character"]] = s
        out.append({"index": kf["index"], "states": states})
    return out


def _check_asked(work: Workdir, cfg: ActivityConfig, extend: int) -> None:
    """Before any work: a cast the floor cannot hold (--characters, or --roles' counts summed) would
    only stall place; --extend has the range of keyframes."""
    asked = sum(n or 1 for _, n in castmod.parse_roles(cfg.roles))
    if cfg.characters or asked:
        limits.check_characters(
            max(cfg.characters, asked),
            load_scene(work.scene_json, check_meshes=False),
            "--characters" if cfg.characters >= asked else "--roles",
        )
    if not 0 <= extend <= limits.RANGES["activity"]["keyframes"][1]:
        raise BadInput(
            f"--extend {extend}: give the number of keyframes to add (1 or more, at most "
            f"{limits.RANGES['activity']['keyframes'][1]})"
        )


def run(work_dir: Path, cfg: ActivityConfig, ctx: Context) -> list[Path]:
    """Plan the activity (see the module docstring); write activity.json and its ledger entry.

    ``ctx.options``: ``user`` (the avatar's states file) and ``extend`` (keyframes to append)."""
    ctx = with_model(ctx)
    model_cfg, seed, force = ctx.model, ctx.seed, ctx.force
    user = Path(ctx.options["user"]) if ctx.options.get("user") else None
    extend = int(ctx.options.get("extend", 0))
    work = Workdir(work_dir)
    packs.activate(packs.given(ctx, cfg.knowledge))  # the packs' vocabulary (and shapes) for this stage
    kb = knowledge.load(cfg.knowledge or None, ctx.options.get(packs.OPTION, ()))
    graph = work.read(work.scene_graph_json, "scene_graph")
    areas = work.read(work.areas_json, "areas")
    scene = work.read(work.scene_json, "scene")
    want_views = model_cfg.backend == "openai" and cfg.views != "none"
    views = work.read(work.views_json, "views") if want_views else None
    _check_asked(work, cfg, extend)

    existing, indices = _existing(work, cfg, extend, force)
    world, aff_data = _world(work, kb, scene, areas, graph, existing, (ctx, cfg))

    override = cfg.scene_type or (
        existing.get("scene_type") if existing and existing.get("scene_type") in kb.scene_types else None
    )
    guess = castmod.infer_scene_type(world, kb, override)
    world.venue = guess.name
    stype = kb.scene_types[guess.name]
    brief_text = cfg.brief or (existing.get("brief", "") if existing else "")
    brief = castmod.read_brief(brief_text, kb, stype)
    roles_opt = castmod.parse_roles(cfg.roles)

    plan, user_id, user_role = _user_avatar(work, world, stype, existing, user, indices)
    p = _Plan(
        world,
        kb,
        graph,
        stype,
        brief,
        guess,
        existing,
        cfg,
        seed,
        plan,
        user_id,
        user_role,
        cfg.characters or None,
        roles_opt,
        brief_text,
        indices,
    )
    images = _view_images(work, areas, views) if views is not None and want_views else []
    with llm.connect(model_cfg, work, STAGE, seed=seed) as model:
        try:
            cast, characters, thoughts, new_keyframes = _ask(model, p, model_cfg.backend == "builtin", images)
        except FALLS_BACK as e:  # the model made the cast, so the built-in reasoner plans it all anew
            if not (isinstance(model, FallbackBackend) and model.may_fall_back(e)):
                raise
            cast, characters, thoughts, new_keyframes = _ask(model, p, True, images, reason_of(e))
        fell_back = list(model.notes)
    before = {s["character"]: s for s in existing["keyframes"][-1]["states"]} if existing else {}
    keyframes = (list(existing["keyframes"]) if existing else []) + _with_paths(world, new_keyframes, before)
    out = _activity_json(existing, guess, brief_text, brief, cast, thoughts, characters, keyframes, world)
    out = clockmod.record(out, p.clock)  # (the time of day: activity-level fields, each keyframe's time)
    errs = check_activity(world, out)
    if errs:
        raise RuntimeError(f"the activity fails its own checks (a bug in vgact): {'; '.join(errs[:3])}")
    aff_in, aff_out = affordance.write(work, aff_data)
    io.write_json(work.activity_json, out, "activity")
    inputs = _inputs(work, aff_in, views, images if model_cfg.images else [], user)
    details = {"knowledge": list(kb.sources), **({"fallback": fell_back} if fell_back else {})}
    work.ledger.record(
        STAGE,
        cfg,
        ctx,
        inputs,
        aff_out + [work.activity_json],
        details=details,
        files=packs.files(packs.given(ctx, cfg.knowledge)),
    )
    return [work.activity_json]  # (affordances.json is recorded, not printed: stdout stays the activity)


def _inputs(work: Workdir, aff_in: list[Path], views, images, user: Path | None) -> list[Path]:
    """The files the activity was planned from, for the ledger: the scene's artifacts, the
    affordances read, the views and the images sent to the model, the user's states file."""
    inputs = [work.scene_json, work.areas_json, work.scene_graph_json] + aff_in
    if views is not None:
        inputs += [work.views_json] + [i.path for i in images]
    return inputs + ([Path(user)] if user is not None else [])


@dataclass(frozen=True)
class _Plan:
    """What every query of one activity run shares (see :func:`_ask`)."""

    world: World
    kb: object
    graph: dict
    stype: object
    brief: object
    guess: object
    existing: dict | None
    cfg: ActivityConfig
    seed: int
    plan: UserPlan | None
    user_id: str | None
    user_role: str | None
    n: int | None
    roles: list
    brief_text: str
    indices: list[int]

    @property
    def clock(self) -> clockmod.Clock:
        """The activity's time of day (activity/clock.py): the brief's, else the venue's default."""
        return clockmod.make(
            self.guess.name, self.brief_text, self.existing, any(r.client for r in self.stype.roles.values())
        )


def _ask(model, p: _Plan, builtin_cast: bool, images: list, fallback: str | None = None):
    """The cast, characters, thoughts and new keyframes, asked chunk by chunk. ``builtin_cast``: the
    built-in reasoner casts (else the model's first answer does, unless extending); ``fallback``:
    why the model's answers were set aside, and every chunk is the built-in reasoner's."""
    cfg, world, existing = p.cfg, p.world, p.existing
    cast, estimate = _cast(
        world, p.kb, p.stype, p.brief, p.guess, existing, builtin_cast, p.n, p.roles, p.seed, p.plan, p.user_role
    )
    characters = (
        list(existing["characters"])
        if existing
        else ([m.as_json() for m in cast.members] if cast is not None else None)
    )
    history = list(existing["keyframes"]) if existing else []
    fixed = p.plan.states if p.plan is not None else {}
    builtin = None
    if cast is not None:
        reasoner = Reasoner(
            world,
            p.kb,
            cast,
            p.stype,
            p.seed,
            p.brief.boosted,
            cfg.max_change_share,
            user_states=fixed,
            guess=p.guess,
            avoided=p.brief.scenario.avoid if p.brief.scenario else (),
        )
        reasoner.clock = p.clock
        builtin = _builtin_answer(reasoner, cast, p.guess, p.brief, characters)
    thoughts: list[str] = []
    new_keyframes: list[dict] = []
    for k, chunk in enumerate(_chunks(p.indices, cfg.keyframes_per_query)):
        q = task.Query(
            chunk,
            history,
            characters,
            first=(k == 0 and existing is None),
            n_characters=p.n,
            roles=p.roles,
            user_id=p.user_id,
            user_role=p.user_role,
            fixed=fixed,
            brief=p.brief_text,
        )
        solve = (lambda q=q: builtin(q)) if builtin else None
        shown = images if (cfg.views == "every" or (cfg.views == "first" and k == 0)) else []
        t = task.build(world, p.graph, p.guess, p.stype.description, q, shown, solve, estimate, cfg.history)
        answer = (model.builtin(t, fallback if k == 0 else None) if fallback else model.ask(t)).data
        if characters is None:
            characters = _answer_characters(answer, p.user_id)
        span = f"keyframes {chunk[0]}-{chunk[-1]}" if len(chunk) > 1 else f"keyframe {chunk[0]}"
        thoughts.append(f"[{span}] {answer['thought'].strip()}")
        kfs = _with_user_thoughts(answer["keyframes"], p.user_id, fixed)
        history = history + kfs
        new_keyframes += kfs
    return cast, characters, thoughts, new_keyframes


def _existing(work: Workdir, cfg: ActivityConfig, extend: int, force: bool):
    """The activity being extended (None for a new one) and the indices of the keyframes to make."""
    if not extend:
        work.guard_edits(STAGE, force, kept=(work.rel(work.affordances_json),))
        return None, list(range(cfg.keyframes))
    existing = work.read(work.activity_json, "activity")
    last = existing["keyframes"][-1]["index"]
    return existing, list(range(last + 1, last + 1 + extend))


def _world(
    work: Workdir, kb, scene: dict, areas: dict, graph: dict, existing: dict | None, run
) -> tuple[World, dict | None]:
    """The world the activity is planned in (activity.world.plan_world, as `vgact validate` and
    evaluation build it), where the activity being extended must pass the stage's checks, with the
    affordances.json to write (None: the hand-edited one is kept; ``run``: the context and config)."""
    ctx, cfg = run
    aff, aff_data = affordance.for_activity(work, kb, packs.given(ctx, cfg.knowledge), ctx.force, ctx.log)
    world = plan_world(scene, areas, graph, kb=kb, scene_path=work.scene_json, activity=existing, affordances=aff)
    errs = check_activity(world, existing) if existing is not None else []
    if errs:
        more = f" (and {len(errs) - 1} more)" if len(errs) > 1 else ""
        raise BadInput(
            f"{work.activity_json}: {errs[0]}{more} — fix it before extending, or make a new one with "
            f"'vgact activity {work.root} --force'"
        )
    return world, aff_data


def _user_avatar(
    work: Workdir, world: World, stype, existing: dict | None, user: Path | None, indices: list[int]
) -> tuple[UserPlan | None, str | None, str | None]:
    """The user's avatar: its states in the new keyframes, its character id and (new activity) its role."""
    plan = None
    user_id = None
    if existing is not None:
        user_id = next((c["id"] for c in existing["characters"] if c.get("user")), None)
    if user is not None:
        if existing is not None and user_id is None:
            raise BadInput(
                f"{work.activity_json} has no user avatar to steer — make the activity with --user first "
                f"('vgact activity {work.root} --user {user} --force')"
            )
        user_id = user_id or "character_0"
    if user_id is not None:
        before = None
        if existing is not None:
            before = next(s for s in existing["keyframes"][-1]["states"] if s["character"] == user_id)
        if user is not None:
            plan = load_user(user, world, indices, before)
        else:  # extending an activity with an avatar but no new file: the avatar stays as it was
            plan = UserPlan(None, {i: before for i in indices})
    user_role = None
    if user_id is not None and existing is None:
        user_role = plan.role or stype.user_role or "user"
    return plan, user_id, user_role


def _view_images(work: Workdir, areas: dict, views: dict) -> list[llm.Image]:
    """The selected views' Set-of-Mark images for the model, each with its marks as text."""
    from ..scenegraph.layout import Layout, view_images

    return view_images(work, views, Layout.from_artifacts(areas, views))


def _cast(
    world: World,
    kb,
    stype,
    brief,
    guess,
    existing: dict | None,
    builtin: bool,
    n: int | None,
    roles_opt,
    seed: int,
    plan: UserPlan | None,
    user_role: str | None,
):
    """The cast (fixed when extending; the built-in reasoner's; None: the model's first answer makes
    it) and, without one, the number of characters the scene's plan expects (for the prompt)."""
    rng = random.Random(f"vgact-cast:{seed}")
    cast = None
    if existing is not None:
        cast = castmod.cast_from_activity(world, kb, stype, existing)
    elif builtin:
        seats = sorted({(s["reference"], s["pose"]) for s in plan.states.values()}) if plan is not None else []
        cast = castmod.build_cast(world, kb, stype, brief, n, roles_opt, rng, user_role, seats, guess.also)
    estimate = None
    if cast is None:
        rows, _ = castmod.plan_counts(world, kb, stype, brief, None, [])
        estimate = sum(k for _, _, k in rows)
    return cast, estimate


def _builtin_answer(reasoner: Reasoner, cast, guess, brief, characters: list[dict] | None):
    """The built-in reasoner's answer to a query, in the form a model answers in."""

    def solve(q: task.Query) -> dict:
        kfs = reasoner.solve(q.history, q.indices)
        prev = q.history[-1] if q.history else None
        text = summary(cast, guess, brief.notes, kfs, q.first, prev)
        return {
            "thought": text,
            "scene_type": guess.name,
            "characters": [{"id": c["id"], "role": c["role"], "party": c.get("party")} for c in (characters or [])],
            "keyframes": kfs,
        }

    return solve


def _answer_characters(answer: dict, user_id: str | None) -> list[dict]:
    """activity.json's characters from the first answer of a model (the avatar marked as the user)."""
    characters = [
        {k: v for k, v in (("id", c["id"]), ("role", c["role"]), ("party", c.get("party"))) if v is not None}
        for c in answer["characters"]
    ]
    if user_id:
        for c in characters:
            if c["id"] == user_id:
                c["user"] = True
    return characters


def _with_user_thoughts(kfs: list[dict], user_id: str | None, fixed: dict) -> list[dict]:
    """The answer's keyframes with the avatar's own words kept its own where its state is fixed."""
    if user_id:
        for kf in kfs:
            for s in kf["states"]:
                if s["character"] == user_id and kf["index"] in fixed:
                    s["thought"] = fixed[kf["index"]].get("thought") or s["thought"]
    return kfs


def _activity_json(
    existing: dict | None,
    guess,
    brief_text: str,
    brief,
    cast,
    thoughts: list[str],
    characters: list[dict],
    keyframes: list[dict],
    world: World,
) -> dict:
    """activity.json: scene type, venues, brief and scenario (kept from an extended one), thoughts, cast,
    entrances, keyframes."""
    out = {"schema": "vgact.activity/1", "scene_type": guess.name}
    if guess.also or (existing and existing.get("venues")):
        out["venues"] = (
            existing.get("venues") if existing and existing.get("venues") else [guess.name] + [v for v, _ in guess.also]
        )
    if brief_text:
        out["brief"] = brief_text
    if cast is not None and brief.scenario is not None:
        out["scenario"] = {"name": brief.scenario.name, "celebrant": cast.celebrant}
    elif existing and existing.get("scenario"):
        out["scenario"] = existing["scenario"]
    prior = existing.get("thought", "") if existing else ""
    out["thought"] = "\n".join(x for x in [prior] + thoughts if x)
    out["characters"] = characters
    out["entrances"] = [e.to_json() for e in world.entrances]  # (where absent characters come in and go out)
    out["keyframes"] = keyframes
    return out


def changed_share(data: dict) -> float:
    """The share of characters whose state changes at least once (a quality figure for benchmarks)."""
    first = {s["character"]: state_key(s) for s in data["keyframes"][0]["states"]}
    moved = set()
    for kf in data["keyframes"][1:]:
        for s in kf["states"]:
            if state_key(s) != first[s["character"]]:
                moved.add(s["character"])
    return len(moved) / max(len(first), 1)
