"""Reachability as a rule of placement: every character stays where the others can walk to.

The free floor of a scene can fall apart into walkable components that no walk joins (a scan
whose floor a row of furniture cuts in two, a room whose door was never modelled). Characters
share one component, the *home*: they meet, talk and hand things over, so each must be able to
walk to the others, and animate walks each of them between its keyframes. The home is the
component from which the activity's states can be taken most often (each state counts once;
ties go to the larger component, then the lower label).

A state the home cannot serve — a standing spot with no reachable floor within reach of its
reference, a seat whose approach is cut off, a bed with no reachable side — is reported, and the
best reachable alternative is taken: the nearest object of the same category (else of the same
shape, else any) that offers the pose from the home; a sitter or sleeper with none stands at its
reference instead. An interaction aimed at the replaced reference follows it to the new one.
"""

from __future__ import annotations

import copy
import math

import numpy as np

from ..shapes import shape_for
from .config import PlaceConfig
from .site import Site


def _states(activity: dict):
    for kf in activity["keyframes"]:
        for st in kf["states"]:
            yield kf, st


def choose_home(activity: dict, site: Site, stand_reach: float) -> int | None:
    """The walkable component that serves most of the activity's states (None: no floor)."""
    comps = site.components()
    if not comps:
        return None
    if len(comps) == 1:
        return next(iter(comps))
    wanted = {(st["reference"], st["pose"]) for _, st in _states(activity) if st["reference"] in site.index}
    best, best_key = None, None
    for label, area in sorted(comps.items()):
        probe = Site.__new__(Site)  # a cheap view of the site restricted to one component
        probe.__dict__.update(site.__dict__)
        probe._spots, probe._cells = {}, {}
        probe.restrict(label)
        served = sum(probe.reachable(ref, pose, stand_reach) for ref, pose in sorted(wanted))
        key = (served, area, -label)
        if best_key is None or key > best_key:
            best, best_key = label, key
    return best


def _offers(site: Site, ref: str, pose: str) -> bool:
    """Whether the object offers the pose at all, reachable or not."""
    if pose == "standing":
        return True
    obj = site.scene.by_name[ref]
    return bool(site.predictor.sitting(obj) if pose == "sitting" else site.predictor.lying(obj))


def _room(site: Site, ref: str, pose: str) -> int:
    """How many characters can take ``pose`` on ``ref`` at once (standing: any number)."""
    if pose == "standing":
        return 1 << 30
    return site.capacity(ref, pose)  # (affordances.json caps the spots: vgact/affordance.py)


def _alternative(site: Site, ref: str, pose: str, stand_reach: float, taken: dict) -> str | None:
    """The nearest reachable object offering ``pose`` with a place still free in the keyframe
    (``taken``: (pose, object) -> characters there): same category, else same shape, else any."""
    obj = site.scene.by_name[ref]
    shape = shape_for(obj.category)
    here = np.array(obj.box.center[:2])
    ranked = []
    for o in site.scene.objects:
        if o.name == ref:
            continue
        tier = 0 if o.category == obj.category else 1 if shape_for(o.category) == shape else 2
        if pose == "standing" and tier > 0:
            continue  # standing beside another kind of thing is no stand-in for this one
        ranked.append((tier, float(np.linalg.norm(np.array(o.box.center[:2]) - here)), o.id, o.name))
    for *_, name in sorted(ranked):
        if taken.get((pose, name), 0) < _room(site, name, pose) and site.reachable(name, pose, stand_reach):
            return name
    return None


FIXED = ("sitting", "lying")
# radians a head may still be off its target with C_o = (1 - cos) / 2 under [place] satisfied (0.05)
TURN_EYES = math.acos(1 - 2 * 0.05)  # 0.45


def _spots(site: Site, st: dict) -> list:
    return (site.sitting if st["pose"] == "sitting" else site.lying)(st["reference"])


def _meet(site: Site, a: dict, b: dict, reach: float, turn: float | None) -> tuple[bool, float]:
    """Whether some spot of ``a`` lies within ``reach`` of some spot of ``b`` with ``b`` no more
    than ``turn`` radians off a seated ``a``'s facing (None: any); and the least distance."""
    pa, pb = _spots(site, a), _spots(site, b)
    if not pa or not pb:
        return True, float("inf")  # (a pose the reference cannot take at all is the activity check's)
    least = float("inf")
    for sa in pa:
        d = np.array([sb.position[:2] for sb in pb]) - np.array(sa.position[:2])
        dist = np.linalg.norm(d, axis=1)
        least = min(least, float(dist.min()))
        ok = dist <= reach + 0.05  # C < 0.05 holds up to 5 cm past D
        if turn is not None and a["pose"] == "sitting":
            off = np.abs((np.arctan2(d[:, 1], d[:, 0]) - sa.yaw + np.pi) % (2 * np.pi) - np.pi)
            ok &= off <= turn + TURN_EYES
        if ok.any():
            return True, least
    return False, least


def keep_partners_near(activity: dict, site: Site, head_yaw_max: float = PlaceConfig.head_yaw_max) -> list[str]:
    """Where a character seated or lying does something with another seated or lying on another
    object (talks to it) and no spots of the two lie near enough, or a seated one would have to
    turn its head past ``head_yaw_max`` (a couch and a bed across the room, two chairs back to
    back), the one addressed stands at the other's reference instead, so that the interaction
    can be met. Changes ``activity`` in place; one line per change."""
    knowledge = getattr(site.predictor, "knowledge", None)
    if knowledge is None:
        return []
    notes = []
    for kf in activity["keyframes"]:
        by = {st["character"]: st for st in kf["states"]}
        for st in kf["states"]:
            other = by.get((st.get("interaction") or {}).get("target"))
            if other is None or st["pose"] not in FIXED or other["pose"] not in FIXED:
                continue
            if other["reference"] == st["reference"] or not {st["reference"], other["reference"]} <= set(site.index):
                continue
            cs = knowledge.lookup(st["interaction"]["verb"], "character").set
            reach = cs.D_seated if cs.D_seated is not None else cs.D
            ok, least = _meet(site, st, other, reach, head_yaw_max if cs.face in ("head", "both") else None)
            if reach is None or ok:
                continue
            why = (
                f"{least:.2f} m apart, {reach:g} m wanted"
                if least > reach + 0.05
                else f"{st['character']} would turn its head more than {head_yaw_max:g} rad"
            )
            notes.append(  # ("unreachable": animate takes the changed pose as place's, as for the others)
                f"keyframe {kf['index']}: {other['character']} {other['pose']} at {other['reference']} is "
                f"unreachable from {st['character']} at {st['reference']} for {st['interaction']['verb']} "
                f"({why}); stands at {st['reference']} instead"
            )
            inter = other.get("interaction") or {}
            if inter.get("target") == other["reference"]:  # (its own seat or bed: no longer at hand)
                inter["target"] = None
            other["pose"], other["reference"] = "standing", st["reference"]
    return notes


def _in_reach_seat(site: Site, target: str, from_: dict, used: dict) -> str | None:
    """The seat nearest ``target`` with a sitting point in its reach still free in the keyframe
    (``used``: (seat, target) -> users; the points of ``from_``, affordances.json's), and one
    the home component reaches."""
    here = site.center[site.index[target]]
    near = sorted((float(np.linalg.norm(site.center[site.index[s]] - here)), s) for s in from_ if s in site.index)
    for _, seat in near:
        seated = sum(n for (s, _), n in used.items() if s == seat)
        if used.get((seat, target), 0) < len(from_[seat]) and seated < site.capacity(seat, "sitting"):
            return seat
    return None


def keep_users_in_reach(activity: dict, site: Site) -> list[str]:
    """Where a seated character uses an object from a seat (eats at a table) and its seat has no
    sitting point left in the object's reach (affordances.json's ``reach``: a couch whose box is
    near the table but whose seats are not, more users than points in reach), it takes the
    nearest seat that has one, else stands at the object. Changes ``activity`` in place; one
    line per change. A plan the activity stage made from the same file changes nothing."""
    aff = site.affordances
    if aff is None:
        return []
    notes = []
    for kf in activity["keyframes"]:
        used: dict = {}  # (seat, target) -> seated users so far (every sitter counts against its seat)
        for st in kf["states"]:
            if st["pose"] == "sitting":
                tgt = (st.get("interaction") or {}).get("target")
                key = (st["reference"], tgt if tgt in site.index else None)
                used[key] = used.get(key, 0) + 1
        for st in kf["states"]:
            tgt, seat = (st.get("interaction") or {}).get("target"), st["reference"]
            from_ = aff.reach_from(tgt) if st["pose"] == "sitting" and tgt in site.index and tgt != seat else None
            if from_ is None or used[(seat, tgt)] <= len(from_.get(seat, ())):
                continue
            used[(seat, tgt)] -= 1
            alt = _in_reach_seat(site, tgt, from_, used)
            head = f"keyframe {kf['index']}: {st['character']} sitting at {seat} has {tgt} out of reach"
            if alt is None:
                st["pose"], st["reference"] = "standing", tgt
                notes.append(f"{head}; stands at {tgt} instead")
                continue
            used[(alt, tgt)] = used.get((alt, tgt), 0) + 1
            st["reference"] = alt
            notes.append(f"{head}; takes {alt} instead")
    return notes


def keep_reachable(activity: dict, site: Site, stand_reach: float) -> tuple[dict, list[str]]:
    """Restrict ``site`` to the home component and reroute what it cannot serve.

    Returns the activity to place (a copy where something changed) and one line per change.
    """
    home = choose_home(activity, site, stand_reach)
    notes: list[str] = []
    if home is None:
        return activity, notes
    split = len(site.components()) > 1
    site.restrict(home)
    out = copy.deepcopy(activity)
    taken: dict = {}  # per keyframe: (pose, object) -> how many characters are there
    for kf in out["keyframes"]:
        taken[kf["index"]] = {}
        for st in kf["states"]:
            key = (st["pose"], st["reference"])
            taken[kf["index"]][key] = taken[kf["index"]].get(key, 0) + 1
    offers: dict = {}  # (object, pose) -> whether it offers the pose (the seat predictor is slow)
    for kf, st in _states(out):
        ref, pose = st["reference"], st["pose"]
        if ref in site.index and (ref, pose) not in offers:
            offers[ref, pose] = _offers(site, ref, pose)
        if ref not in site.index or not offers[ref, pose] or site.reachable(ref, pose, stand_reach):
            continue  # (a pose the reference cannot take at all is the activity check's to refuse)
        why = (
            "the walkable floor is split and it lies apart from the characters'"
            if split
            else "no walkable floor reaches it"
        )
        here = taken[kf["index"]]
        alt = _alternative(site, ref, pose, stand_reach, here)
        head = f"keyframe {kf['index']}: {st['character']} {pose} at {ref} is unreachable ({why})"
        if alt is None and pose != "standing" and site.reachable(ref, "standing", stand_reach):
            st["pose"] = "standing"
            notes.append(f"{head}; stands at it instead")
            continue
        if alt is None:
            st["pose"] = "standing"  # (as it says: a seat nobody reaches is no seat to check)
            notes.append(f"{head}; stands on the nearest reachable floor instead")
            continue
        here[(pose, ref)] -= 1
        here[(pose, alt)] = here.get((pose, alt), 0) + 1
        st["reference"] = alt
        inter = st.get("interaction") or {}
        if inter.get("target") == ref:
            inter["target"] = alt
        notes.append(f"{head}; {'uses' if pose == 'standing' else 'takes'} {alt} instead")
    notes += keep_users_in_reach(out, site)
    notes += keep_partners_near(out, site)
    return (out if notes else activity), notes
