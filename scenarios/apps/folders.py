"""Output folders named after what ran, never overwritten silently."""

from __future__ import annotations

from pathlib import Path

from scenarios.errors import InputError


def _used(path: Path) -> bool:
    return path.exists() and (not path.is_dir() or any(path.iterdir()))


def output_folder(default: Path, explicit: str | None = None, force: bool = False) -> Path:
    """The folder a run or comparison writes into.

    Parameters
    ----------
    default : pathlib.Path
        ``runs/<name>``: when it is already used, the next free ``<name>-2``, ``<name>-3``, ...
    explicit : str, optional
        ``--out``: used as given; an error if it already holds files (unless ``force``).
    force : bool
        Write into the folder even if it holds an earlier run (``--force``).

    Returns
    -------
    pathlib.Path
        The folder (not created).
    """
    if explicit is not None:
        path = Path(explicit)
        if _used(path) and not force:
            raise InputError(f"the output folder {path} already holds files", fix="choose another --out, or --force")
        return path
    if force or not _used(default):
        return default
    number = 2
    while _used(default.with_name(f"{default.name}-{number}")):
        number += 1
    return default.with_name(f"{default.name}-{number}")
