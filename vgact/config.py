"""Typed, frozen stage configs: dataclass defaults, overridden by a TOML file, then by CLI flags.

Each stage has a dataclass here whose field defaults are vgact's defaults (the paper's values
where the paper gives one). ``configs/default.toml`` lists the same values for reference and a
test keeps the two in step. ``--config FILE.toml`` overrides any of them, by stage section:

    [render]
    min_mark_share = 0.03
"""

from __future__ import annotations

import dataclasses
import typing
from pathlib import Path
from typing import Any, TypeVar

from .errors import BadInput

T = TypeVar("T")

# section name in the TOML file -> dataclass; filled by register()
SECTIONS: dict[str, type] = {}


def register(section: str):
    """Class decorator: make a frozen config dataclass loadable from ``[section]``."""

    def deco(cls):
        SECTIONS[section] = cls
        cls._section = section
        return cls

    return deco


def _register_all() -> None:
    """Import every module that registers a section, so one file can configure every stage."""
    import importlib
    import pkgutil

    from . import stages

    for m in pkgutil.iter_modules(stages.__path__, "vgact.stages."):
        importlib.import_module(m.name)
    importlib.import_module("vgact.llm.config")
    importlib.import_module("vgact.limits")


def read_toml(path: Path | None) -> dict:
    """Parse a config file; a missing or malformed file is a one-line BadInput."""
    if path is None:
        return {}
    from .io import load_toml

    data = load_toml(path, "config file", "check the --config path")
    _register_all()
    unknown = sorted(set(data) - set(SECTIONS))
    if unknown:
        raise BadInput(f"{path}: unknown section [{unknown[0]}] — known sections: {', '.join(sorted(SECTIONS))}")
    return data


def _coerce(cls, name: str, value: Any, where: str):
    hints = typing.get_type_hints(cls)
    want = hints[name]
    origin = typing.get_origin(want)
    ok_types: tuple = ()
    if want is float:
        ok_types = (int, float)
    elif want in (int, str, bool):
        ok_types = (want,)
    elif origin in (tuple, list):
        if isinstance(value, list):
            return tuple(value)
        ok_types = (list,)
    elif origin is typing.Union or str(origin) == "types.UnionType":
        args = [a for a in typing.get_args(want) if a is not type(None)]
        if value is None or any(isinstance(value, a if a is not float else (int, float)) for a in args):
            return float(value) if float in args and isinstance(value, int) and not isinstance(value, bool) else value
        ok_types = tuple(args)
    else:
        return value
    if isinstance(value, bool) and want is not bool:
        raise BadInput(f"{where}: {name} must be {want.__name__}, got a boolean — fix the value")
    if not isinstance(value, ok_types):
        raise BadInput(f"{where}: {name} must be {getattr(want, '__name__', want)}, got {value!r} — fix the value")
    return float(value) if want is float else value


def load(cls: type[T], file: Path | None = None, overrides: dict | None = None) -> T:
    """Build ``cls`` from its defaults, the file's ``[section]`` and CLI ``overrides`` (None = unset)."""
    section = cls._section
    data = read_toml(file).get(section, {})
    fields = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - fields)
    if unknown:
        raise BadInput(f"{file}: [{section}] has no setting {unknown[0]!r} — known: {', '.join(sorted(fields))}")
    values = {k: _coerce(cls, k, v, f"{file} [{section}]") for k, v in data.items()}
    for k, v in (overrides or {}).items():
        if v is not None:
            values[k] = _coerce(cls, k, v, f"option --{k.replace('_', '-')}")
    cfg = cls(**values)
    check = getattr(cfg, "check", None)
    if check is not None:
        check()
    return cfg


def as_dict(cfg) -> dict:
    """The resolved config as plain JSON-ready data, for ``<stage>.config.json``."""
    return dataclasses.asdict(cfg)
