"""Cueing algorithms by name: the entry-point group ``cuebench.algorithms``, or ``package.module:Class``.

A scenario's ``[algorithm] type`` names the class that cues it:

- a name registered in the entry-point group :data:`GROUP` (the shipped ``mpc`` and
  ``washout`` are declared in ``pyproject.toml`` like any installed plugin), or
- ``package.module:Class``, imported from the Python path (the working folder is on it, so
  ``examples.my_algorithm:FirstOrderWashout`` works from a checkout).

The class implements :class:`cueing.interface.CueingAlgorithm` (checked here, with an error
naming what is missing) and is built with ``Class.from_config(config, context)``. Its own
settings table, ``[algorithm.<key>]`` (``key``: the registered name, or the class name for
``module:Class``), becomes ``config``: an instance of the class's ``Config`` dataclass when it
declares one (typed: unknown keys and wrong types are errors, with did-you-mean), else a
plain dict. See ``docs/algorithms.md``.
"""

from __future__ import annotations

import dataclasses
import difflib
import importlib
import os
import sys
from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import Any

from cueing.interface import AlgorithmContext, CueingAlgorithm
from platform_model.limits import ReferenceWorkspace
from scenarios.config_io import from_dict, to_dict
from scenarios.errors import InputError

GROUP = "cuebench.algorithms"
"""Entry-point group in which packages register cueing algorithms by name."""

METHODS = ("from_config", "reset", "make_step")
"""What the class must define (:class:`cueing.interface.CueingAlgorithm`)."""

PROPERTIES = ("control_period_s", "preview_steps")
"""What a built algorithm must have (properties or attributes)."""

FIX = "implement cueing.interface.CueingAlgorithm (see docs/algorithms.md and examples/my_algorithm.py)"


def registered() -> dict[str, Any]:
    """The algorithms registered in :data:`GROUP`, name -> entry point (not yet imported)."""
    return {ep.name: ep for ep in entry_points(group=GROUP)}


def _import(kind: str) -> Any:
    """Import ``package.module:Class``, with the working folder on the path (as ``python -m`` has it)."""
    module_name, _, qualname = kind.partition(":")
    cwd = os.getcwd()
    added = cwd not in sys.path
    if added:
        sys.path.append(cwd)
    try:
        obj: Any = importlib.import_module(module_name)
    except ImportError as exc:
        raise InputError(
            f"algorithm.type '{kind}': cannot import module '{module_name}' ({exc})",
            fix="run from the folder that holds the module, add it to PYTHONPATH, or install its package",
        ) from None
    finally:
        if added:
            sys.path.remove(cwd)
    for part in qualname.split("."):
        if not hasattr(obj, part):
            raise InputError(f"algorithm.type '{kind}': module '{module_name}' has no '{qualname}'")
        obj = getattr(obj, part)
    return obj


def check_class(cls: Any, kind: str) -> None:
    """Raise an :class:`InputError` naming what ``cls`` lacks to be a cueing algorithm class."""
    if not isinstance(cls, type):
        raise InputError(f"algorithm.type '{kind}' is not a class but {type(cls).__name__}", fix=FIX)
    missing = [name for name in METHODS if not callable(getattr(cls, name, None))]
    if missing:
        raise InputError(f"algorithm.type '{kind}' ({cls.__name__}) does not implement the cueing interface: "
                         f"missing {', '.join(missing)}", fix=FIX)
    config = getattr(cls, "Config", None)
    if config is not None and not (isinstance(config, type) and dataclasses.is_dataclass(config)):
        raise InputError(f"algorithm.type '{kind}': {cls.__name__}.Config must be a dataclass", fix=FIX)


def resolve(kind: str) -> type:
    """The algorithm class ``kind`` names (registered name or ``package.module:Class``), checked."""
    if not isinstance(kind, str) or not kind:
        raise InputError(f"algorithm.type must be a name or 'package.module:Class', got {kind!r}")
    if ":" in kind:
        cls = _import(kind)
    else:
        known = registered()
        if kind not in known:
            close = difflib.get_close_matches(kind, list(known), n=2)
            hint = f"did you mean {' or '.join(close)}? " if close else ""
            names = ", ".join(sorted(known)) or "none (reinstall cuebench, pip install -e ., to register them)"
            raise InputError(f"unknown algorithm.type '{kind}'",
                             fix=f"{hint}registered: {names}; or 'package.module:Class'")
        cls = known[kind].load()
    check_class(cls, kind)
    return cls


def settings_key(kind: str) -> str:
    """Name of the settings table ``[algorithm.<key>]`` of algorithm type ``kind``."""
    return kind.rpartition(":")[2].rpartition(".")[2] if ":" in kind else kind


@dataclass(frozen=True)
class AlgorithmSpec:
    """A scenario's cueing algorithm: the class and its parsed settings.

    Parameters
    ----------
    kind : str
        ``[algorithm] type`` as written (``mpc``, ``washout``, ``package.module:Class``).
    cls : type
        The algorithm class (checked by :func:`check_class`).
    config : object
        Its settings: an instance of ``cls.Config``, or a dict when it declares none.
    """

    kind: str
    cls: type
    config: Any

    @classmethod
    def of(cls, kind: str, config: Any = None) -> "AlgorithmSpec":
        """The spec of algorithm ``kind`` with ``config`` (default: its ``Config()``, or ``{}``)."""
        algorithm = resolve(kind)
        if config is None:
            config_class = getattr(algorithm, "Config", None)
            config = config_class() if config_class is not None else {}
        return cls(kind, algorithm, config)

    @property
    def key(self) -> str:
        """The settings table's name under ``[algorithm]``."""
        return settings_key(self.kind)

    def build(self, workspace: ReferenceWorkspace, period_s: float) -> CueingAlgorithm:
        """The algorithm for this workspace and control period (``cls.from_config``)."""
        try:
            algorithm = self.cls.from_config(self.config, AlgorithmContext(workspace, period_s))
        except ImportError as exc:
            raise InputError(f"algorithm '{self.kind}': {exc}",
                             fix="install the missing package (the MPC's DAQP backend: pip install 'cuebench[daqp]', "
                                 "or set algorithm.mpc.backend = 'piqp')") from None
        except ValueError as exc:
            raise InputError(f"algorithm.{self.key}: {exc}") from None
        missing = [name for name in PROPERTIES if not hasattr(algorithm, name)]
        if missing:
            raise InputError(f"algorithm '{self.kind}' built an object without {', '.join(missing)}", fix=FIX)
        if abs(algorithm.control_period_s - period_s) > 1e-12:
            raise InputError(f"algorithm '{self.kind}' runs at {algorithm.control_period_s} s, "
                             f"the plant at {period_s} s")
        return algorithm

    def summary(self) -> dict[str, Any]:
        """Plain data for ``metrics.json``: type, class and settings."""
        settings = to_dict(self.config) if dataclasses.is_dataclass(self.config) else dict(self.config)
        return {"type": self.kind, "class": f"{self.cls.__module__}:{self.cls.__qualname__}", self.key: settings}


def algorithm_spec(kind: str, settings: dict[str, Any] | None, where: str = "algorithm") -> AlgorithmSpec:
    """Resolve ``kind`` and parse its settings table (``where.<key>`` in messages)."""
    algorithm = resolve(kind)
    key = settings_key(kind)
    table = settings or {}
    if not isinstance(table, dict):
        raise InputError(f"{where}.{key} must be a table, got {table!r}")
    config_class = getattr(algorithm, "Config", None)
    config = from_dict(config_class, table, f"{where}.{key}") if config_class is not None else dict(table)
    return AlgorithmSpec(kind, algorithm, config)
