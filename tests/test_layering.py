"""The structure of the package: no import circles, layers that import downwards, short modules."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent / "pfik"

#: Modules allowed past 500 lines, each with its cap and the reason.
LONG_MODULES = {
    # One algorithm each (de Berg et al., chapter 6), rewritten neither here nor planned to be.
    "pfik/freespace/decomposition.py": 780,
    "pfik/freespace/trapezoidal_map.py": 780,
    # The checker's class: construction, validation, the public queries and their docs
    # (the batch kernels are pfik/collision/batch.py).
    "pfik/collision/checker.py": 620,
}


def _modules() -> dict[str, Path]:
    out = {}
    for path in sorted(ROOT.rglob("*.py")):
        parts = path.relative_to(ROOT.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


def _imports(path: Path, module: str, top_level_only: bool) -> set[str]:
    """The pfik modules ``module`` imports (at import time when ``top_level_only``)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    nodes = tree.body if top_level_only else list(ast.walk(tree))
    found: set[str] = set()
    for node in nodes:
        if isinstance(node, ast.If) and top_level_only:  # TYPE_CHECKING blocks do not run
            continue
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.startswith("pfik")}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package.split(".")[: len(package.split(".")) - node.level + 1]
                                + ([base] if base else []))
            if base.startswith("pfik"):
                found.add(base)
                found |= {f"{base}.{a.name}" for a in node.names}
    return found


def test_no_import_circles_at_import_time():
    modules = _modules()
    graph = {m: {i for i in _imports(p, m, True) if i in modules and i != m}
             for m, p in modules.items()}
    # A package importing its own submodules is how packages are built, not a circle.
    for m in graph:
        graph[m] = {i for i in graph[m] if not i.startswith(m + ".")}
    state: dict[str, int] = {}
    cycle: list[str] = []

    def visit(m: str, stack: list[str]) -> bool:
        state[m] = 1
        for n in sorted(graph[m]):
            if state.get(n) == 1:
                cycle.extend([*stack[stack.index(n):], m, n] if n in stack else [m, n])
                return True
            if n not in state and visit(n, [*stack, m]):
                return True
        state[m] = 2
        return False

    for m in sorted(graph):
        if m not in state and visit(m, []):
            break
    assert not cycle, " -> ".join(cycle)


@pytest.mark.parametrize(("lower", "upper"), [
    ("pfik.experiments", "pfik.viz"),
    ("pfik.planning", "pfik.viz"),
    ("pfik.planning", "pfik.experiments"),
    ("pfik.planning", "pfik.cli"),
    ("pfik.freespace", "pfik.planning"),
    ("pfik.freespace", "pfik.ik"),
    ("pfik.freespace", "pfik.collision"),
])
def test_layers_import_downwards_only(lower, upper):
    offenders = [m for m, p in _modules().items() if m.startswith(lower)
                 and any(i.startswith(upper) for i in _imports(p, m, False))]
    assert offenders == []


def _fresh_python(code: str) -> subprocess.CompletedProcess:
    """Run ``code`` in a new interpreter; fail with its stderr unless it exits 0."""
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=300, env={"MPLBACKEND": "Agg", "PATH": ""})
    assert done.returncode == 0, done.stderr[-2000:]
    return done


def test_each_module_imports_first_in_a_fresh_process():
    # Importing every module first, each in a clean pfik state, finds a circle
    # that only bites in some import order.
    names = sorted(_modules())
    code = (
        "import importlib, sys\n"
        f"for name in {names!r}:\n"
        "    for loaded in [m for m in sys.modules if m == 'pfik' or m.startswith('pfik.')]:\n"
        "        del sys.modules[loaded]\n"
        "    importlib.import_module(name)\n"
    )
    _fresh_python(code)


def test_modules_stay_short():
    too_long = {}
    for path in sorted(ROOT.rglob("*.py")):
        rel = str(path.relative_to(ROOT.parent))
        lines = len(path.read_text(encoding="utf-8").splitlines())
        if lines > LONG_MODULES.get(rel, 500):
            too_long[rel] = lines
    assert too_long == {}


def _foreign_private(node: ast.Attribute) -> bool:
    """``x._name`` where ``x`` is another object: not ``self``/``cls`` (or ``other`` of the
    same class in ``__eq__``), nor reached from them through private attributes only
    (``self._map._lx`` is the object's own internals, ``self.tmap._component`` another's)."""
    chain = []
    value = node.value
    while isinstance(value, ast.Attribute):
        chain.append(value.attr)
        value = value.value
    if not isinstance(value, ast.Name):
        return True
    return value.id not in ("self", "cls", "other") or any(not a.startswith("_") for a in chain)


@pytest.mark.parametrize("package", ["planning", "freespace", "experiments"])
def test_no_private_attributes_read_across_modules(package):
    offenders = []
    for path in sorted((ROOT / package).glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if (isinstance(node, ast.Attribute) and node.attr.startswith("_")
                    and not node.attr.startswith("__") and _foreign_private(node)):
                offenders.append(f"{path.name}:{node.lineno} .{node.attr}")
    assert offenders == []


def test_the_import_graph_sees_imports():
    # The checks above rest on _imports finding what a module imports.
    path = ROOT / "planning" / "plan.py"
    found = _imports(path, "pfik.planning.plan", True)
    assert {"pfik.planning.follow", "pfik.planning.prepare", "pfik.scene"} <= found
    assert "pfik.collision" not in found  # imported inside plan(), not at import time
    assert "pfik.collision" in _imports(path, "pfik.planning.plan", False)


def test_every_public_module_is_reached_from_a_bare_import_of_pfik():
    # The documentation writes pfik.passages.horn(6), pfik.planning.prepare(...):
    # after `import pfik` alone, each loads on first use (and not before).
    public = sorted(p.stem if p.is_file() else p.name for p in ROOT.iterdir()
                    if not p.name.startswith("_") and (p.suffix == ".py" or (p / "__init__.py").exists()))
    eager = {"chain", "errors", "io", "scene"}  # imported by pfik/__init__.py itself
    lazy = [m for m in public if m not in eager | {"cli"}]
    code = (
        "import sys, pfik\n"
        f"lazy = {lazy!r}\n"
        "assert not [m for m in lazy if 'pfik.' + m in sys.modules], 'loaded too early'\n"
        "for m in lazy:\n"
        "    assert getattr(pfik, m) is sys.modules['pfik.' + m], m\n"
        "try:\n"
        "    pfik.no_such_module\n"
        "except AttributeError as e:\n"
        "    assert str(e) == \"module 'pfik' has no attribute 'no_such_module'\", e\n"
        "else:\n"
        "    raise SystemExit('no AttributeError')\n"
        "print(pfik.passages.horn(6).name)\n"
    )
    done = _fresh_python(code)
    assert done.stdout.strip() == "horn-6"
