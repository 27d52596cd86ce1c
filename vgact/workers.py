"""One object per worker process of a multiprocessing pool (a candidate renderer, a video painter).

multiprocessing restarts a worker for ever when its initializer raises, so the error of building
the object is kept and raised from the worker's first task instead.
"""

from __future__ import annotations

_obj = None
_failed: BaseException | None = None


def init(factory, *args) -> None:
    """Pool initializer: build this worker's object as ``factory(*args)``."""
    global _obj, _failed
    try:
        _obj = factory(*args)
    except Exception as e:
        _failed = e


def this():
    """This worker's object (raises the error that building it gave)."""
    if _failed is not None:
        raise _failed
    return _obj
