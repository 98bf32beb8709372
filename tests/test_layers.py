"""The package's layers point one way: each stage imports only from the stages below it (the
pipeline model -> control -> analysis -> explore -> outputs -> studies -> api -> cli), lazy
imports inside functions included; and every stage says in its docstring what it holds."""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest

from conftest import ROOT

PACKAGE = ROOT / "envelope"
#: the stages bottom up; a module may import its own stage and the ones before it
STAGES = ("frame", "files", "compiled", "config", "model", "control", "analysis", "explore",
          "outputs", "studies", "api", "progress", "cli", "__init__")
RANK = {"frame": 0, "files": 0, "compiled": 0, "config": 1, "model": 2, "control": 3,
        "analysis": 4, "explore": 5, "outputs": 6, "studies": 7, "api": 8, "progress": 9,
        "cli": 9, "__init__": 10}


def _module(path: Path) -> list[str]:
    return list(path.relative_to(ROOT).with_suffix("").parts)


def _imports(path: Path) -> list[tuple[int, str]]:
    """(line, absolute module) of every envelope import in ``path``."""
    here = _module(path)
    package = here[:-1] if here[-1] != "__init__" else here[:-1]
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[:len(package) - (node.level - 1)]
                target = ".".join([*base, node.module] if node.module else base)
            else:
                target = node.module or ""
            names = [f"{target}.{a.name}" for a in node.names]
            out += [(node.lineno, n if _is_module(n) else target) for n in names]
        elif isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
    return [(line, t) for line, t in out if t == "envelope" or t.startswith("envelope.")]


def _is_module(name: str) -> bool:
    parts = name.split(".")
    return (ROOT.joinpath(*parts).with_suffix(".py").is_file()
            or (ROOT.joinpath(*parts) / "__init__.py").is_file())


def _stage(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def test_every_module_belongs_to_a_stage():
    stages = {_stage(".".join(_module(p))) for p in PACKAGE.rglob("*.py")}
    assert stages <= set(STAGES), stages - set(STAGES)


def test_imports_point_down_the_pipeline():
    upward = []
    for path in sorted(PACKAGE.rglob("*.py")):
        me = _stage(".".join(_module(path)))
        for line, target in _imports(path):
            if RANK[_stage(target)] > RANK[me]:
                upward.append(f"{path.relative_to(ROOT)}:{line} ({me}) imports {target}")
    assert upward == []


@pytest.mark.parametrize("stage", ["config", "model", "control", "analysis", "explore",
                                   "outputs", "studies", "api"])
def test_every_stage_says_what_it_holds(stage):
    doc = importlib.import_module(f"envelope.{stage}").__doc__
    assert doc and len(doc.split()) >= 8, stage
