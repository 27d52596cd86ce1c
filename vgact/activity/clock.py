"""The clock of an activity: the time of day at each keyframe, and what it makes likely.

Every activity has a time of day. The brief sets it ("a Saturday morning", "dinner time", "7 pm");
otherwise the venue's default start does (vgact/knowledge/clock.toml ``[venues]``). Each keyframe
moves it on by ``minutes_per_keyframe``. A venue with clients and opening hours starts within
them (a shop's customers come while it is open). The clock shapes the plan through the weights of
the activities (clock.toml ``[activities]``: sleep at night, meals and cooking at meal times);
activity.json records it as ``time_of_day``, ``minutes_per_keyframe`` and each keyframe's ``time``.
All time knowledge is in clock.toml; this module only reads it.
"""

from __future__ import annotations

import re
import tomllib
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import NamedTuple

DAY = 24 * 60
TABLE = Path(__file__).resolve().parent.parent / "knowledge" / "clock.toml"
_HHMM = re.compile(r"\b([01]?[0-9]|2[0-3])[:.h]([0-5][0-9])\b")
_AMPM = re.compile(r"\b(1[0-2]|0?[1-9])(?::([0-5][0-9]))?\s*(a\.?m\.?|p\.?m\.?)(?![a-z])")


def minutes(hhmm: str) -> int:
    """ "HH:MM" -> minutes of the day."""
    h, m = str(hhmm).split(":")
    return int(h) % 24 * 60 + int(m)


def hhmm(t: int) -> str:
    """Minutes of the day (any integer) -> "HH:MM"."""
    t %= DAY
    return f"{t // 60:02d}:{t % 60:02d}"


def within(t: int, span: tuple[int, int]) -> bool:
    """Whether minute ``t`` lies in ``span`` [from, to) (which may pass midnight)."""
    a, b = span
    t %= DAY
    return a <= t < b if a <= b else (t >= a or t < b)


@dataclass(frozen=True)
class Hours:
    """When an activity happens: its spans, and its weight factors inside and outside them."""

    spans: tuple[tuple[int, int], ...]
    inside: float = 1.0
    outside: float = 1.0
    meal: bool = False
    fed: float = 1.0
    """The factor once the character has had a meal (any meal activity's verb: no second dinner)."""
    after_meal: bool = False
    """Only once someone has had a meal (no washing the dishes before anyone ate)."""
    once: bool = False
    """Once per character in an activity (nobody gets food at the fridge twice)."""
    serves: str = ""
    """The group meal that one who ends this at its meal time calls the household to (cooking)."""

    def factor(self, t: int) -> float:
        """The weight factor at minute ``t``."""
        if not self.spans:
            return 1.0
        return self.inside if any(within(t, s) for s in self.spans) else self.outside


@dataclass(frozen=True)
class ClockTable:
    """clock.toml, read."""

    step: int
    start: int
    venues: dict = field(default_factory=dict)
    """scene type -> (start minute or None, opening span or None)."""
    words: tuple[tuple[str, int], ...] = ()
    """brief phrase -> minute, the longest first."""
    hours: dict = field(default_factory=dict)
    """activity name -> :class:`Hours`."""


@lru_cache(maxsize=4)
def table(path: Path = TABLE) -> ClockTable:
    """The clock knowledge (vgact/knowledge/clock.toml)."""
    t = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    c = t.get("day") or {}
    venues = {}
    for name, v in (t.get("venues") or {}).items():
        op = v.get("open")
        venues[name] = (
            minutes(v["start"]) if v.get("start") else None,
            (minutes(op[0]), minutes(op[1])) if op else None,
        )
    words = tuple(
        sorted(((k.lower(), minutes(v)) for k, v in (t.get("brief") or {}).items()), key=lambda kv: -len(kv[0]))
    )
    hours = {
        name: Hours(
            tuple((minutes(a), minutes(b)) for a, b in v.get("hours") or []),
            float(v.get("inside", 1.0)),
            float(v.get("outside", 1.0)),
            bool(v.get("meal", False)),
            float(v.get("fed", 1.0)),
            bool(v.get("after_meal", False)),
            bool(v.get("once", False)),
            str(v.get("serves", "")),
        )
        for name, v in (t.get("activities") or {}).items()
    }
    return ClockTable(int(c.get("minutes_per_keyframe", 15)), minutes(c.get("start", "18:00")), venues, words, hours)


def from_brief(text: str) -> int | None:
    """The time of day a brief names (an explicit "19:30" or "7 pm", else its longest time word), or None."""
    low = (text or "").lower()
    m = _HHMM.search(low)
    if m:
        return int(m.group(1)) * 60 + int(m.group(2))
    m = _AMPM.search(low)
    if m:
        h = int(m.group(1)) % 12 + (12 if m.group(3).startswith("p") else 0)
        return h * 60 + int(m.group(2) or 0)
    for phrase, t in table().words:
        if re.search(rf"\b{re.escape(phrase)}\b", low):
            return t
    return None


@dataclass(frozen=True)
class Clock:
    """The time of day of one activity: ``start`` at keyframe 0, ``step`` minutes per keyframe."""

    start: int
    step: int
    why: str = ""

    def at(self, index: int) -> int:
        """Minutes of the day at keyframe ``index``."""
        return (self.start + self.step * index) % DAY

    def label(self, index: int) -> str:
        """ "HH:MM" at keyframe ``index``."""
        return hhmm(self.at(index))

    def factor(self, activity: str, index: int) -> float:
        """The clock's weight factor for ``activity`` at keyframe ``index`` (1 when the table says nothing)."""
        h = table().hours.get(activity)
        return 1.0 if h is None else h.factor(self.at(index))

    def fields(self) -> dict:
        """activity.json's activity-level clock fields."""
        return {"time_of_day": hhmm(self.start), "minutes_per_keyframe": self.step}


def make(scene_type: str, brief: str = "", existing: dict | None = None, clients: bool = True) -> Clock:
    """The clock of an activity: an extended one's own, else the brief's time, else the venue's
    default; a venue with clients and opening hours starts within them."""
    tab = table()
    if existing and existing.get("time_of_day"):
        return Clock(minutes(existing["time_of_day"]), int(existing.get("minutes_per_keyframe") or tab.step), "kept")
    start, opening = tab.venues.get(scene_type, (None, None))
    asked = from_brief(brief)
    if asked is not None:
        if clients and opening is not None and not within(asked, opening):
            return Clock(
                opening[0], tab.step, f"the brief's {hhmm(asked)} is outside opening hours: opens {hhmm(opening[0])}"
            )
        return Clock(asked, tab.step, f"the brief says {hhmm(asked)}")
    if start is not None:
        return Clock(start, tab.step, f"a {scene_type} at {hhmm(start)} (its default)")
    return Clock(tab.start, tab.step, f"{hhmm(tab.start)} (the default)")


def factor(clock: Clock | None, activity: str, index: int | None, meals=None) -> float:
    """The clock's weight factor for ``activity`` at keyframe ``index`` (1 without a clock).
    ``meals()``: (whether this character has had a meal, whether anyone has[, the verbs it has
    done]: :class:`Meals`), asked only when the activity's factor depends on it."""
    if clock is None or index is None:
        return 1.0
    f = clock.factor(activity, index)
    h = table().hours.get(activity)
    if h is not None and meals is not None and (h.fed != 1.0 or h.after_meal or h.once):
        got = meals()
        mine, anyone = got[0], got[1]
        f *= (h.fed if mine else 1.0) * (0.0 if h.after_meal and not anyone else 1.0)
        if h.once and len(got) > 2 and activity in got[2]:
            f = 0.0
    return f


def shape(clock: Clock | None, weights: dict[str, float], index: int | None, meals=None) -> dict[str, float]:
    """``weights`` (activity -> weight) as the clock at keyframe ``index`` makes them (those it
    rules out dropped; all of them ruled out: unchanged); unchanged without a clock."""
    if clock is None or index is None:
        return weights
    if meals is not None:
        meals = lru_cache(maxsize=1)(meals)  # (asked once however many activities depend on it)
    out = {}
    for a, w in weights.items():
        f = factor(clock, a, index, meals)
        if f > 0:
            out[a] = w * f
    return out or weights


class Meals(NamedTuple):
    """What the clock asks of a character's day so far."""

    mine: bool
    """Whether it has had a meal."""
    anyone: bool
    """Whether anyone has."""
    done: frozenset[str] = frozenset()
    """The activities whose verb it has done (for ``once``)."""


def meals(history: list[dict], verbs: set[str], cid: str, named: dict[str, str] | None = None) -> Meals:
    """Whether ``cid`` has had a meal in ``history`` (a state doing one of the meal activities'
    ``verbs``), whether anyone has, and the activities of ``named`` (activity -> verb) whose verb
    ``cid`` has done."""
    mine = anyone = False
    done: set[str] = set()
    for kf in history:
        for st in kf["states"]:
            v = (st.get("interaction") or {}).get("verb")
            if st["character"] == cid and v:
                done.add(v)
            if v in verbs:
                anyone = True
                mine = mine or st["character"] == cid
    return Meals(mine, anyone, frozenset(n for n, v in (named or {}).items() if v in done))


def serves(activity: str | None) -> str:
    """The group meal that one who ends ``activity`` at that meal's time calls the household to
    (clock.toml ``serves``: the cook), or ""."""
    h = table().hours.get(activity or "")
    return h.serves if h is not None else ""


def meal_activities() -> frozenset[str]:
    """The activities clock.toml calls meals."""
    return frozenset(a for a, h in table().hours.items() if h.meal)


def stamp(clock: Clock, keyframes: list[dict]) -> list[dict]:
    """Keyframes with their ``time`` ("HH:MM", after ``index``) where they have none yet."""
    out = []
    for kf in keyframes:
        if "time" in kf:
            out.append(kf)
            continue
        out.append(
            {"index": kf["index"], "time": clock.label(kf["index"]), **{k: v for k, v in kf.items() if k != "index"}}
        )
    return out


def record(activity: dict, clock: Clock) -> dict:
    """``activity`` (activity.json) with its clock: ``time_of_day`` and ``minutes_per_keyframe``
    before its characters, a ``time`` on every keyframe."""
    out = {}
    for k, v in activity.items():
        if k in ("time_of_day", "minutes_per_keyframe"):
            continue
        if k == "characters":
            out.update(clock.fields())
        out[k] = stamp(clock, v) if k == "keyframes" else v
    return out
