"""The import direction of the packages: platform_model <- cueing <- scenarios <- outputs <- apps.

``cueing`` reads only Table 1, the field checks and the constants of ``platform_model``, and
never MuJoCo; ``platform_model`` knows nothing of cueing or scenarios; the scenarios core
(scenario, loop, targets, sources) knows nothing of its outputs or applications, and the
outputs nothing of the applications.
"""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

CUEING_MAY_READ = {"platform_model.limits", "platform_model.checks", "platform_model.constants"}


def _imports(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


def _module(path: Path) -> str:
    return ".".join(path.relative_to(ROOT).with_suffix("").parts)


def _forbidden(module: str, imported: str) -> bool:
    top = imported.split(".")[0]
    if module.startswith("platform_model"):
        return top in ("cueing", "scenarios")
    if module.startswith("cueing"):
        return top in ("scenarios", "mujoco") or (top == "platform_model" and imported not in CUEING_MAY_READ)
    if module.startswith(("scenarios.apps", "scenarios.tune", "scenarios.live")):
        return False
    if module.startswith("scenarios.outputs"):
        return imported.startswith("scenarios.apps")
    if module.startswith("scenarios"):
        return imported.startswith(("scenarios.outputs", "scenarios.apps"))
    return False


MODULES = sorted(p for package in ("platform_model", "cueing", "scenarios") for p in (ROOT / package).rglob("*.py"))


@pytest.mark.parametrize("path", MODULES, ids=lambda p: _module(p))
def test_imports_point_down_the_layers(path):
    module = _module(path)
    wrong = sorted(name for name in _imports(path) if _forbidden(module, name))
    assert not wrong, f"{module} imports {wrong}"


def test_the_rule_catches_an_upward_import():
    assert _forbidden("platform_model.plant", "cueing.interface")
    assert _forbidden("cueing.mpc.controller", "platform_model.plant")
    assert _forbidden("scenarios.loop", "scenarios.outputs.trace")
    assert not _forbidden("cueing.mpc.config", "platform_model.checks")
