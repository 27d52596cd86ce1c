"""`vgact evaluate WORK`: score every artifact of a run; write report.json (vgact.report/1).

The scores are in vgact.evaluation, one module per artifact; this file runs them over whatever
the work dir holds, writes the report, and prints a short table on stderr (stdout gets the
path). A section whose artifact is not there yet says so (``"status": "missing"`` and the
command that makes it) instead of failing the whole report, so evaluate runs after any stage.

``summary`` flattens the headline scores into one mapping (``"placement.satisfied": 1.0``):
what `make batch` tabulates and tests/test_regression.py holds against its floors.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

from .. import __version__, io, packs
from ..errors import BadInput, VgactError
from ..packs import activate
from ..workdir import Workdir
from . import STAGES, Context

STAGE = "evaluate"

# (summary key, what is better: "high" or "low") — the headline scores, in table order
SUMMARY: tuple[tuple[str, str], ...] = (
    ("views.coverage", "high"),
    ("views.components", "low"),
    ("views.selection_share", "low"),
    ("views.images_sent", "low"),
    ("scene_graph.precision", "high"),
    ("scene_graph.recall", "high"),
    ("activity.validity", "high"),
    ("activity.path_share", "high"),
    ("activity.nearest_choice", "high"),
    ("activity.state_changes_per_character", "high"),
    ("venue.venue_fit", "high"),
    ("venue.explained_share", "high"),
    ("story.precondition_violations", "low"),
    ("story.repeated_steps", "low"),
    ("story.interplay", "high"),
    ("story.reasoned_changes", "high"),
    ("story.keeps_share", "low"),
    ("story.through_entrance", "high"),
    ("story.lonely_joins", "low"),
    ("story.split_groups", "low"),
    ("story.sleep_against_clock", "low"),
    ("story.services_out_of_order", "low"),
    ("story.slow_service", "low"),
    ("story.max_service_wait", "low"),
    ("placement.satisfied", "high"),
    ("placement.character_overlaps", "low"),
    ("placement.furniture_overlaps", "low"),
    ("placement.on_spot", "high"),
    ("placement.facing_error_deg", "low"),
    ("animation.collision_free", "high"),
    ("animation.detour", "low"),
    ("animation.continuity", "high"),
    ("animation.walker_min_distance", "high"),
    ("animation.close_passes", "low"),
    ("animation.still_min_distance", "high"),
    ("animation.still_close_passes", "low"),
    ("cost.wall_s", "low"),
    ("cost.total_tokens", "low"),
)
SECTIONS = tuple(name for s in STAGES for name in s.reports) + ("cost",)
"""report.json's sections: those the table gives each stage (activity: activity, venue, story), then the cost."""
SCORERS = {
    "views": "vgact.evaluation.views",
    "scene_graph": "vgact.evaluation.graph",
    "activity": "vgact.evaluation.activity",
    "venue": "vgact.evaluation.venue",
    "story": "vgact.evaluation.story",
    "placement": "vgact.evaluation.placement",
    "animation": "vgact.evaluation.animation",
}
"""Section -> the module whose ``score(run, cfg)`` fills it (imported on first use), for every
section but the cost."""


@dataclass(frozen=True)
class EvaluateConfig:
    """Tolerances of the scores (see docs/evaluate.md)."""

    overlap_tolerance: float = 0.05
    """Metres two bodies (or a body and furniture) may interpenetrate before it counts as an overlap: a
    cell of place's floor grid."""
    spot_tolerance: float = 0.05
    """Metres from a sitting (lying) point within which a seated character is on it."""
    facing_tolerance: float = 30.0
    """Degrees between a character's gaze and the direction to its conversation partner that still count
    as facing it."""
    nearest_slack: float = 0.5
    """Metres by which a chosen object may be farther than the nearest of its category and still count as
    the nearest."""
    nearest_share: float = 0.1
    """... or by this share of the nearest one's walking distance, whichever is more (1 m in 10 is not a
    worse choice)."""
    walk_resolution: float = 0.1
    """Metres per cell of the grid that measures walking distances between objects."""
    walk_clearance: float = 0.2
    """Metres walking routes keep from obstacles (a body does not pass a 10 cm gap)."""
    path_step: float = 0.02
    """Metres between the points of a walk checked for collisions."""
    continuity_tolerance: float = 0.02
    """Metres an animation may jump between two timeline entries before it counts as a break."""
    close_pass: float = 0.6
    """Metres: two characters walking at the same instant nearer than this pass close."""
    still_close: float = 0.3
    """Metres: a walker nearer than this to a character standing, sitting or lying still passes through it."""

    def check(self) -> None:
        """Raise BadInput for a tolerance out of range."""
        for name in (
            "overlap_tolerance",
            "spot_tolerance",
            "nearest_slack",
            "nearest_share",
            "walk_clearance",
            "continuity_tolerance",
            "close_pass",
            "still_close",
        ):
            if not getattr(self, name) >= 0:
                raise BadInput(f"[evaluate] {name} must be >= 0, got {getattr(self, name)}")
        if not 0 < self.facing_tolerance <= 180:
            raise BadInput(f"[evaluate] facing_tolerance must be in (0, 180] degrees, got {self.facing_tolerance}")
        if not 0.01 <= self.walk_resolution <= 0.5:
            raise BadInput(f"[evaluate] walk_resolution must be between 0.01 and 0.5 m, got {self.walk_resolution}")
        if not 0.001 <= self.path_step <= 0.2:
            raise BadInput(f"[evaluate] path_step must be between 0.001 and 0.2 m, got {self.path_step}")


def _section(fn, run, cfg, **kw) -> dict:
    from ..evaluation import Missing, NotApplicable

    try:
        return fn(run, cfg, **kw)
    except Missing as e:
        return {"status": "missing", "reason": str(e)}
    except NotApplicable as e:
        return {"status": "not applicable", "reason": str(e)}
    except VgactError as e:  # an artifact that contradicts another: say so, score the rest
        return {"status": "failed", "reason": " ".join(str(e).split())}


def summary(sections: dict) -> dict:
    """The headline scores as one flat mapping, None where a section or score is absent."""
    out = {}
    for key, _ in SUMMARY:
        sec, name = key.split(".", 1)
        body = sections.get(sec) or {}
        value = body.get(name) if body.get("status") == "scored" else None
        out[key] = value if isinstance(value, (int, float)) else None  # ("not applicable": null)
    return out


def evaluate(
    work_dir: Path, cfg: EvaluateConfig | None = None, previous: dict | None = None, given_packs: tuple[str, ...] = ()
) -> tuple[dict, list[Path]]:
    """Score the run in ``work_dir``: (report.json's content, the artifacts read)."""
    import importlib

    from ..evaluation import Run, cost

    cfg = cfg or EvaluateConfig()
    t0 = time.perf_counter()
    work = Workdir(work_dir)
    if not work.root.is_dir():
        raise BadInput(f"{work.root}: work dir not found — run 'vgact run SCENE -o {work.root}' first")
    run = Run(work, given_packs=tuple(given_packs))
    activate(run.packs("place"))  # the scores of placement measure seats on the shapes place drew
    if not run.has("scene.json"):
        work.require(work.scene_json)  # nothing to score without the scene: say which command makes it
    sections = {
        name: _section(importlib.import_module(SCORERS[name]).score, run, cfg) for name in SECTIONS if name != "cost"
    }
    sections["cost"] = _section(cost.score, run, cfg, previous=previous, own_s=time.perf_counter() - t0)
    scene = run.maybe("scene.json") or {}
    report = {
        "schema": "vgact.report/1",
        "scene": scene.get("name"),
        "vgact_version": __version__,
        "summary": summary(sections),
        "sections": sections,
        "warnings": list(dict.fromkeys(run.warnings)),
    }
    inputs = list(dict.fromkeys(run.read_paths))
    inputs += sorted(work.llm_dir.glob("*.usage.json")) if work.llm_dir.is_dir() else []
    return report, inputs


def format_score(v, rounded_from: float = 1000) -> str:
    """A score for a table: '—' for none, yes/no, integers as they are, else 3 decimals
    trimmed (whole numbers from ``rounded_from`` up)."""
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int):
        return str(v)
    return f"{v:.3f}".rstrip("0").rstrip(".") if abs(v) < rounded_from else f"{v:.0f}"


def table(report: dict):
    """A rich table of the summary (one row per score), with each missing section's reason."""
    from rich.table import Table

    t = Table(title=f"vgact evaluate: {report.get('scene') or ''}".strip(), show_lines=False)
    t.add_column("score")
    t.add_column("value", justify="right")
    t.add_column("", style="dim")
    sections = report["sections"]
    shown = set()
    for key, better in SUMMARY:
        sec = key.split(".", 1)[0]
        body = sections.get(sec, {})
        if body.get("status") != "scored":
            if sec not in shown:
                t.add_row(sec, "—", f"{body.get('status')}: {body.get('reason', '')}"[:80])
                shown.add(sec)
            continue
        shown.add(sec)
        t.add_row(
            key, format_score(report["summary"][key]), "higher is better" if better == "high" else "lower is better"
        )
    return t


def rendered_table(report: dict) -> str:
    """The table as text for stderr (in colour when stderr is a terminal)."""
    from rich.console import Console

    console = Console(stderr=True)
    with console.capture() as cap:
        console.print(table(report))
    return cap.get().rstrip("\n")


def _files_read(work: Workdir, ctx: Context) -> list[Path]:
    """The packs and tables the scores read: evaluate's --knowledge, or those the scored stages recorded."""
    if packs.given(ctx):
        return packs.files(packs.given(ctx))
    try:
        entries = work.ledger.entries()
    except VgactError:
        return []
    found = {f for rec in entries.values() for f in (rec.get("files") or {})}
    return [Path(f) for f in sorted(found) if Path(f).exists()]


def run(work_dir: Path, cfg: EvaluateConfig, ctx: Context) -> list[Path]:
    """Score the run in ``work_dir``; write report.json and its ledger entry; log the table."""
    work = Workdir(work_dir)
    if work.root.is_dir():
        work.guard_edits(STAGE, ctx.force)
    previous = None
    if work.report_json.exists():
        try:
            previous = io.read_json(work.report_json, "report")
        except VgactError:
            previous = None
    report, inputs = evaluate(work.root, cfg, previous, packs.given(ctx))
    io.write_json(work.report_json, report, "report")
    work.ledger.record(STAGE, cfg, ctx, inputs, [work.report_json], files=_files_read(work, ctx))
    ctx.log(rendered_table(report))
    for w in report["warnings"]:
        ctx.log(f"warning: {w}")
    return [work.report_json]
