"""Names that become parts of paths, and where a run or a sweep may write and delete.

A scenario's name is its default run folder (``runs/<name>``), a sweep's name its default
sweep folder (``runs/sweeps/<name>``), and a sweep group's name begins each of its run IDs
(``<sweep folder>/runs/<run ID>``, a folder the sweep deletes and rewrites when it reruns the
run). So each must be one plain path component. **Choice: such a name is rejected, not
sanitised**: a rewritten name would put the records somewhere the user did not name, and
two different names could collapse into one folder. Rejected: anything but a string, the
empty or all-blank name, ``.``, any ``..``, the separators ``/`` and ``\\`` (a separator on
Windows, and a backslash name is a trap for whoever copies the folder there), ``:`` (a
drive on Windows) and control characters (NUL would be a ``ValueError`` deep in ``open``).
"""

from __future__ import annotations

from pathlib import Path

PLAIN_NAME = "a name without path separators or '..'"
_FORBIDDEN = set("/\\:") | {chr(c) for c in range(32)} | {"\x7f"}


def is_plain_name(name) -> bool:
    """True if ``name`` can be used as one path component inside a folder we own."""
    return (
        isinstance(name, str)
        and name.strip() != ""
        and name != "."
        and ".." not in name
        and not _FORBIDDEN.intersection(name)
    )


def name_error(where: str, name) -> str:
    """The one-line message for a name :func:`is_plain_name` rejects."""
    return f"{where}: got {name!r}, expected {PLAIN_NAME}"


def is_inside(root, path) -> bool:
    """True if ``path`` lies strictly inside the folder ``root``, symbolic links resolved
    (for both: a folder reached through a link that leaves ``root`` is outside it)."""
    root, path = Path(root).resolve(), Path(path).resolve()
    return path != root and path.is_relative_to(root)
