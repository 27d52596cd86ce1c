"""How much of a scene a venue explains: the share of its distinctive objects the venue has a use for.

A venue *explains* a category when it names it: in its ``signs`` or ``need``, as a role's home, or
in the ``at`` of an activity its roles do; a venue with a role that uses whatever is there (``auto``)
explains every category that has a use. A category is *telling* by how few venues explain it
(an inverse document frequency over the knowledge base's venues): a chair or a table, which most
venues use, weighs little; a car lift or a kiln, which no venue explains, weighs the most. Walls,
plants, lamps (the ``decor`` category and the labels of ``[inert]``) do not count at all.

``explained share`` = the telling weight of the scene's objects the venue explains / the telling
weight of all of them (at most ``CAP`` objects of a category count). :func:`choose` picks, among
the venues whose signs reach their ``min_score``, the one with the highest share, when it explains
:data:`MARGIN` more than the best-scoring venue (else that one); below :data:`HALF` it is not
forced on the scene (:mod:`vgact.activity.cast` plans the scene from what the objects afford and
keeps the venue for the rooms it explains).
Everything here is a pure function of counts and the knowledge base.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import TYPE_CHECKING, Iterable, Mapping

from .. import vocabulary
from .kbtypes import Knowledge, SceneType

if TYPE_CHECKING:
    from .world import World

HALF = 0.5
"""Below this explained share the best venue does not decide the whole scene."""
CAP = 10
"""At most this many objects of one category count (forty chairs are not forty clues)."""
MARGIN = 0.15
"""A venue of a lower score wins only by explaining this much more of the scene than the best-scoring
one (two venues that explain a scene about as well are told apart by their signs)."""


@dataclass(frozen=True)
class Fit:
    """One venue's fit to a scene: its explained share and the categories it leaves unexplained."""

    venue: str
    share: float
    unexplained: tuple[str, ...]


def explains(t: SceneType, kb: Knowledge, auto: bool = True) -> frozenset[str]:
    """The categories venue ``t`` names (signs, need, the signs of its room types, homes, its roles'
    activities), and with
    ``auto`` every category with a use when a role of it uses whatever is there (``auto = true``)."""
    out = set(t.signs) | set(t.need)
    for room in t.rooms:  # (a home's dining room explains its chairs, its utility room the washer)
        kind = kb.room_kinds.get(room)
        out |= set(kind.signs) if kind is not None else set()
    if auto and any(r.auto for r in t.roles.values()):
        out |= {c.name for c in kb.categories.values() if c.uses}
    seated = False  # whether its roles use something from a seat at it (a café's tables, from their chairs)
    for r in t.roles.values():
        out |= set(r.home_at)
        for a in list(r.activities) + list(r.start) + list(r.after):
            act = kb.activities.get(a)
            if act is not None:
                out |= set(act.at) | set(act.lead_at) | set(act.client_at)
                seated = seated or any(_from_seat(kb, c, act.verb) for c in act.at)
    return frozenset(out | (kb.kinds("work_seat") if seated else set()))


def _from_seat(kb: Knowledge, category: str, verb: str) -> bool:
    c = kb.categories.get(category)
    return c is not None and any(u.from_seat and u.pose == "sitting" and u.verb == verb for u in c.uses)


_TABLES: dict[int, tuple] = {}


def _tables(kb: Knowledge) -> tuple[dict[str, frozenset[str]], dict[str, float], float]:
    hit = _TABLES.get(id(kb))
    if hit is not None and hit[0] is kb:
        return hit[1]
    venues = {n: explains(t, kb) for n, t in kb.scene_types.items() if n != "generic"}
    n = len(venues)
    df: dict[str, int] = {}  # (by what venues name, not by what their roles may use: a kiln stays telling)
    for cats in (explains(t, kb, False) for n, t in kb.scene_types.items() if n != "generic"):
        for c in cats:
            df[c] = df.get(c, 0) + 1
    weight = {c: math.log((n + 1) / (k + 1)) for c, k in df.items()}
    out = (venues, weight, math.log(n + 1))
    _TABLES[id(kb)] = (kb, out)  # (the knowledge bases are cached by their loader: a handful per process)
    return out


def telling(kb: Knowledge, category: str) -> float:
    """How telling an object of ``category`` (a knowledge-base name, or an unknown label) is."""
    _, weight, top = _tables(kb)
    return weight.get(category, top)


def ornaments(kb: Knowledge) -> frozenset[str]:
    """Categories that tell nothing of a venue: the ``plain`` ones (decor) and those that hang or
    stand in every kind of place (``[inert]`` value ``ornament``: a painting), used where they are
    the point (a gallery)."""
    return frozenset(k for k, v in kb.inert.items() if v == "ornament") | kb.kinds("plain")


def distinctive(counts: Mapping[str, int], inert: Iterable[str] = ()) -> dict[str, int]:
    """``counts`` without the categories that tell nothing (``inert``: plain ones, ornaments), each capped at CAP."""
    skip = set(inert)
    return {c: min(n, CAP) for c, n in counts.items() if n > 0 and c not in skip}


def fit(kb: Knowledge, venue: str, counts: Mapping[str, int]) -> Fit:
    """Venue ``venue``'s explained share of ``counts`` (category -> objects, already distinctive)."""
    venues, _, _ = _tables(kb)
    cats = venues.get(venue, frozenset())
    total = sum(telling(kb, c) * n for c, n in counts.items())
    if total <= 0:
        return Fit(venue, 1.0, ())
    got = sum(telling(kb, c) * n for c, n in counts.items() if c in cats)
    left = sorted((c for c in counts if c not in cats), key=lambda c: (-telling(kb, c) * counts[c], c))
    return Fit(venue, round(got / total, 3), tuple(left))


def unexplained_by_all(kb: Knowledge, counts: Mapping[str, int]) -> tuple[str, ...]:
    """The scene's categories that no venue of ``kb`` explains (most telling first)."""
    venues, _, _ = _tables(kb)
    known = set().union(*venues.values()) if venues else set()
    return tuple(sorted((c for c in counts if c not in known), key=lambda c: (-telling(kb, c) * counts[c], c)))


def choose(kb: Knowledge, counts: Mapping[str, int], scores: Mapping[str, float]) -> Fit | None:
    """Among venues whose score reaches their ``min_score``, the one explaining the most of
    ``counts`` (ties: the higher score, then the name); None when no venue qualifies."""
    ok = [v for v, s in scores.items() if v in kb.scene_types and s >= kb.scene_types[v].min_score]
    if not ok:
        return None
    fits = {v: fit(kb, v, counts) for v in ok}
    leader = min(ok, key=lambda v: (-scores[v], v))
    best = min(ok, key=lambda v: (-fits[v].share, -scores[v], v))
    return fits[best] if fits[best].share > fits[leader].share + MARGIN else fits[leader]


def label_key(label: str) -> str:
    """A label as the knowledge base spells categories: snake case (``TVStand`` -> ``tv_stand``,
    ``Corner/Side Table`` -> ``corner_side_table``)."""
    s = re.sub(r"(?<=[a-z0-9])(?=[A-Z])|(?<=[A-Z])(?=[A-Z][a-z])", "_", label.strip())
    return re.sub(r"[^a-z0-9]+", "_", s.lower()).strip("_")


def inert_kind(kb: Knowledge, label: str) -> str | None:
    """fixture, carried or clutter for a label of ``[inert]`` (exact, then its last word), else None."""
    key = label_key(label)
    # exact, its last word, singular, then the classes ScanNet's label map gives it (``socks`` -> clothes)
    for k in (key, key.rsplit("_", 1)[-1], vocabulary.singular(key), *vocabulary.scan_classes(key)):
        if k in kb.inert:
            return str(kb.inert[k])
    return None


def scene_counts(world: "World") -> dict[str, int]:
    """Category (the knowledge base's name, or the scene's label when unknown) -> its objects,
    without the ones that tell nothing (decor, inert labels), capped."""
    counts: dict[str, int] = {}
    for o in world.objects.values():
        if o.kind is None and inert_kind(world.kb, o.category):
            continue
        k = o.kind or label_key(o.category)
        counts[k] = counts.get(k, 0) + 1
    return distinctive(counts, ornaments(world.kb))


def nobody(world: "World", kb: Knowledge) -> str:
    """``; nobody here explains: a, b`` for the scene's categories no venue explains (or "")."""
    left = unexplained_by_all(kb, scene_counts(world))
    return f"; nobody here explains: {', '.join(left[:6])}" if left else ""


def pick(world: "World", kb: Knowledge, scores: Mapping[str, float]) -> Fit | None:
    """:func:`choose` for a scene."""
    return choose(kb, scene_counts(world), scores)


def verdict(world: "World", kb: Knowledge, best: Fit) -> tuple[str, str, tuple[tuple[str, frozenset], ...]]:
    """The venue to plan with, its reason, and (for a venue not forced on the scene) the rooms or
    areas where it explains at least half of the objects, to keep it there."""
    counts = scene_counts(world)
    nobody = unexplained_by_all(kb, counts)
    names = ", ".join(nobody[:6]) or "none"
    if best.share >= HALF:
        return (
            best.venue,
            (
                f"{best.venue} (explains {best.share:.0%} of the scene's distinctive objects; "
                f"unexplained: {', '.join(best.unexplained[:6]) or 'none'})"
            ),
            (),
        )
    rooms: dict[str, dict[str, int]] = {}
    for o in world.objects.values():
        if o.kind is None and inert_kind(kb, o.category):
            continue
        key = o.room if o.room is not None else o.area
        c = o.kind or label_key(o.category)
        rooms.setdefault(key, {})[c] = rooms.setdefault(key, {}).get(c, 0) + 1
    orn = ornaments(kb)
    keep = frozenset(
        k for k, c in rooms.items() if distinctive(c, orn) and fit(kb, best.venue, distinctive(c, orn)).share >= HALF
    )
    reason = (
        f"no venue explains half of the scene (best: {best.venue}, {best.share:.0%}); planned from what the "
        f"objects afford{f', with {best.venue} in {len(keep)} of its areas' if keep else ''}; "
        f"nobody here explains: {names}"
    )
    return "generic", reason, (((best.venue, keep),) if keep else ())


def context(world: "World", kb: Knowledge, venue: str) -> str:
    """For a model's prompt: how much of the scene ``venue`` explains and what no venue explains
    (the built-in map's reading, which the model may correct)."""
    counts = scene_counts(world)
    nobody = unexplained_by_all(kb, counts)
    left = f"; no venue of vgact's explains {', '.join(nobody[:8])}" if nobody else ""
    if venue not in kb.scene_types or venue == "generic" or not counts:
        return f"vgact's venue map reads no venue here{left}" if venue == "generic" else ""
    f = fit(kb, venue, counts)
    rest = f"; {venue} leaves unexplained: {', '.join(f.unexplained[:8])}" if f.unexplained else ""
    share = f"{venue} explains {f.share:.0%} of the scene's distinctive objects"
    return f"{share} (walls, plants, lamps, paintings not counted){rest}{left}"
