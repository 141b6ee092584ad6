"""The package's floors: imports run downward only (a module may import its own floor and those below)."""

import ast
from pathlib import Path

import corridorsb3

PKG = Path(corridorsb3.__file__).resolve().parent
FLOORS = {"fileio": 0, "sim": 1, "control": 2, "envs": 3, "analysis": 4, "bridges": 5, "benchmarl": 5, "learn": 6,
          "cli": 7, "cli_parser": 7}


def _floor(dotted: str) -> int | None:
    parts = dotted.split(".")
    return FLOORS.get(parts[1]) if len(parts) > 1 and parts[0] == "corridorsb3" else None


def _imports(path: Path):
    """``(line, imported corridorsb3 module)`` of every import in ``path``, function-level ones included."""
    module = "corridorsb3." + ".".join(path.relative_to(PKG).with_suffix("").parts)
    package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
    yield from _imports_of(path.read_text(), package)


def _imports_of(source: str, package: str):
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            names = [a.name for a in node.names]
            if target == "corridorsb3" and names == ["__version__"]:
                continue  # a constant of the package itself
            if not node.module or target == "corridorsb3":  # ``from . import engine``: the modules themselves
                targets = [f"{target}.{n}" for n in names]
            else:
                targets = [target]
            for t in targets:
                yield node.lineno, t
        elif isinstance(node, ast.Import):
            for a in node.names:
                yield node.lineno, a.name


def test_every_module_sits_on_a_floor():
    for path in PKG.rglob("*.py"):
        rel = path.relative_to(PKG)
        if rel.parts == ("__init__.py",):
            continue
        assert rel.parts[0].removesuffix(".py") in FLOORS, f"{rel} is on no floor"


def test_imports_run_downward_only():
    wrong = []
    for path in PKG.rglob("*.py"):
        rel = path.relative_to(PKG)
        if rel.parts == ("__init__.py",):
            continue  # the facade re-exports the public names of every floor
        own = FLOORS[rel.parts[0].removesuffix(".py")]
        for line, target in _imports(path):
            floor = _floor(target)
            if target.startswith("corridorsb3") and (floor is None or floor > own):
                wrong.append(f"{rel}:{line} imports {target}")
    assert not wrong, wrong


def test_the_checker_sees_upward_and_absolute_imports():
    src = "import corridorsb3.learn.training\ndef f():\n    from ..learn.modelio import load_policy\n" \
          "    from . import engine\n    from .. import __version__\n"
    found = sorted(_imports_of(src, "corridorsb3.sim"))
    assert found == [(1, "corridorsb3.learn.training"), (3, "corridorsb3.learn.modelio"), (4, "corridorsb3.sim.engine")]
    assert [_floor(t) for _, t in found] == [FLOORS["learn"], FLOORS["learn"], 1]
