"""Error classes; only cli.py maps them to exit codes."""

from __future__ import annotations


class VgactError(Exception):
    """A user-facing error: bad input or a missing prerequisite (exit status 2).

    The message is one line that names the problem and the fix.
    """

    exit_code = 2


class BadInput(VgactError):
    """An input file or option is malformed or contradicts the scene."""


class MissingArtifact(VgactError):
    """A stage's prerequisite artifact is not in the work dir."""

    def __init__(self, path, command: str):
        super().__init__(f"{path.name} not found in {path.parent}/ — run '{command}' first")
        self.path = path
        self.command = command


class RenderError(VgactError):
    """Offscreen rendering failed (no GL context, a mesh that cannot be drawn)."""


class EnvironmentFault(VgactError):
    """The machine refused a write or a read: a full disk, a read-only folder, no permission."""


_ENV_FIXES = {
    "ENOSPC": "the disk is full — free some space and rerun (the work dir holds what the last finished stage wrote)",
    "EDQUOT": "the disk quota is used up — free some space and rerun",
    "EROFS": "the folder is on a read-only file system — choose a writable work dir",
    "EACCES": "permission denied — fix the folder's permissions, or choose another work dir",
    "EPERM": "operation not permitted — fix the folder's permissions, or choose another work dir",
    "EMFILE": "too many open files — raise 'ulimit -n' and rerun",
    "ENAMETOOLONG": "a file name is too long — choose a shorter work dir path",
    "ENOTDIR": "a part of the path is a file, not a folder — choose another path",
}


def environment_fault(e: OSError) -> EnvironmentFault | None:
    """A one-line error for an OSError the environment caused, or None for any other (a bug)."""
    import errno

    name = errno.errorcode.get(e.errno or 0)
    if name not in _ENV_FIXES:
        return None
    where = e.filename if e.filename is not None else "vgact"
    return EnvironmentFault(f"{where}: {_ENV_FIXES[name]} ({name})")
