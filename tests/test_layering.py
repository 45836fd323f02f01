"""The layers import downward only, and nothing imports the command line.

Every import of every module of ``jgear`` is read from its syntax tree (module level and inside functions: a lazy
import is an import), resolved to the jgear package it names and checked against the layer order below. A module
may import its own package and any lower layer; the same layer only where listed as a peer below it."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent / "jgear"

# lowest first. A package may import the packages before it in this order (within a row too: the row's order is the
# order), never one after it. Rows group what sits at one level of the architecture (docs/architecture.md).
LAYERS = [
    # no physics: errors, names, numerics, files, progress, figures
    ("errors", "_members", "_config", "io", "plotting"),
    ("geometry",),
    ("tooth",),  # the tooth as a beam on a foundation: section integrals, quadrature, fillet foundation
    ("faults", "stiffness"),  # faults are values the stiffness reads; both use the tooth
    ("dynamics",),
    ("signals",),  # acquisition of simulated records (uses the dynamics) and the processing of any record
    ("case",),  # the case file and the assembly of meshes and models from it
    ("fe",),  # the finite-element reference: geometry from a case, no dependants
    ("updating", "sweep", "discovery"),
    ("demo",),
    ("cli",),
]
RANK = {name: float(rank) for rank, name in enumerate(n for row in LAYERS for n in row)}


def _package(module: str) -> str:
    return module.split(".")[0]


def _imports(path: Path, root: Path = ROOT):
    """(line, imported jgear module relative to the package, e.g. "tooth._section") for every import in ``path``."""
    here = ("jgear", *path.relative_to(root).with_suffix("").parts)  # ("jgear", "faults", "_crack")
    package = here[:-1] if here[-1] != "__init__" else here[:-1]
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("jgear."):
                    yield node.lineno, alias.name.removeprefix("jgear.")
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                target = ".".join([*base, *(node.module.split(".") if node.module else [])])
            else:
                target = node.module or ""
            if target == "jgear":  # from jgear import x / from . import x at the top: x is the module
                for alias in node.names:
                    yield node.lineno, alias.name
            elif target.startswith("jgear."):
                mod = target.removeprefix("jgear.")
                if node.level and not node.module:  # from . import _x / from .. import faults
                    for alias in node.names:
                        yield node.lineno, f"{mod}.{alias.name}"
                else:
                    yield node.lineno, mod


def violations(root: Path = ROOT) -> list[str]:
    found = []
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root).with_suffix("")
        own = rel.parts[0]
        if own == "__init__" or own == "__main__":
            continue
        own_rank = RANK.get(own)
        if own_rank is None:
            found.append(f"{path.relative_to(root)}: package {own!r} has no layer (add it to LAYERS)")
            continue
        for line, target in _imports(path, root):
            pkg = _package(target)
            if pkg == own:
                continue
            if pkg not in RANK:
                if pkg in ("__version__",):
                    continue
                found.append(f"{path.relative_to(root)}:{line}: imports jgear.{target}, which has no layer")
                continue
            rank = RANK[pkg]
            if rank >= own_rank:
                found.append(f"{path.relative_to(root)}:{line}: {own} imports jgear.{target}, which is not below it "
                             f"in the layer order")
    return found


def test_layers_import_downward_only():
    assert violations() == []


def test_nothing_imports_the_command_line():
    users = [v for v in violations() if "jgear.cli" in v]
    assert users == []


def test_the_check_finds_an_upward_import(tmp_path):
    """A deliberate upward import (the geometry importing the dynamics, lazily inside a function) is caught."""
    import shutil

    copy = tmp_path / "jgear"
    shutil.copytree(ROOT, copy, ignore=shutil.ignore_patterns("__pycache__"))
    target = copy / "geometry" / "_pair.py"
    target.write_text(target.read_text()
                      + "\n\ndef _upward():\n    from ..dynamics import simulate\n    return simulate\n")
    (copy / "faults" / "_bad.py").write_text("from jgear.cli import main\n")
    found = violations(copy)
    assert any("geometry/_pair.py" in v and "jgear.dynamics" in v for v in found), found
    assert any("faults/_bad.py" in v and "jgear.cli" in v for v in found), found


@pytest.mark.parametrize("package",
                         sorted({p.relative_to(ROOT).parts[0] for p in ROOT.rglob("*.py")} - {"__init__.py"}))
def test_every_package_has_a_layer(package):
    assert package.removesuffix(".py") in RANK
