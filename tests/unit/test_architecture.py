"""The package's layout keeps its promises: no import cycle (function-level imports included),
``import jetcore`` loads neither pandas, scipy nor matplotlib, no library code touches
matplotlib's global state, only a model's own subpackage names the model, and every document
the code or the README points to exists in the repository."""

import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest

from jetcore.models import registry

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = ROOT / "python" / "jetcore"


def module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def modules() -> dict:
    return {module_name(p): p for p in PACKAGE.rglob("*.py")}


def imports_of(name: str, path: Path, known: set) -> set:
    """Every jetcore module ``name`` imports, at any depth of its code (a ``from X import y``
    counts as X.y when that is a module)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in known else base for a in node.names]
        else:
            continue
        out |= {t for t in targets if t in known and t != name}
    return out


def graph() -> dict:
    mods = modules()
    known = set(mods)
    g = {name: imports_of(name, path, known) for name, path in mods.items()}
    # The registry imports each model's kind by name on first use: count those edges too.
    g["jetcore.models.registry"] |= set(registry.ENTRIES.values())
    return g


def test_the_import_graph_has_no_cycle():
    g = graph()
    index, low, stack, on_stack, cycles = {}, {}, [], set(), []

    def visit(v):  # Tarjan's strongly connected components
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in g.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                cycles.append(sorted(comp))

    sys.setrecursionlimit(10_000)
    for v in g:
        if v not in index:
            visit(v)
    assert cycles == [], f"import cycles: {cycles}"


@pytest.mark.parametrize("statement", ["import jetcore", "import jetcore.models.gas, jetcore.models.jet",
                                       "import jetcore.cli"])
def test_light_imports_load_no_heavy_library(statement):
    heavy = "{'pandas', 'scipy', 'matplotlib', 'tqdm', 'jinja2', 'dask', 'SALib', 'threadpoolctl'}"
    code = f"{statement}; import sys; print(sorted({{m.split('.')[0] for m in sys.modules}} & {heavy}))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]", f"{statement} loads {out.strip()}"


def test_no_library_code_touches_global_matplotlib_state():
    offenders = []
    for name, path in modules().items():
        text = path.read_text(encoding="utf-8")
        if re.search(r"matplotlib\.use\(|import matplotlib\.pyplot|from matplotlib import pyplot", text):
            offenders.append(name)
    assert offenders == []


def test_only_a_models_own_subpackage_names_it():
    """No code outside a model's subpackage (and the registry that lists them) dispatches on a
    model's name. Docstrings, and the bundled datasets' definitions (data: which model made each
    file), are not dispatch."""
    names = set(registry.ENTRIES) | {k.short for k in registry.kinds()}
    allowed = {"jetcore.models.registry", "jetcore.data.bundled"}
    found = []
    for name, path in modules().items():
        if name in allowed or any(name.startswith(f"jetcore.models.{k.short}") for k in registry.kinds()):
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"))
        docstrings = {id(n.body[0].value) for n in ast.walk(tree)
                      if isinstance(n, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef))
                      and n.body and isinstance(n.body[0], ast.Expr) and isinstance(n.body[0].value, ast.Constant)}
        for node in ast.walk(tree):
            if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docstrings:
                if node.value in names:
                    found.append(f"{name}:{node.lineno}: {node.value!r}")
    # The CLI's command named "jet" is a command, not a dispatch on the model.
    found = [f for f in found if not (f.startswith("jetcore.cli.models:") and f.endswith("'jet'"))]
    assert found == []


DOC_REF = re.compile(r"(?:\.\./shared/)?(?:spec|docs)/[A-Za-z0-9_./-]+\.md")


@pytest.mark.parametrize("tree", ["python", "rust", "README.md", "docs", "benchmarks", "tests"])
def test_every_document_reference_resolves_inside_the_repository(tree):
    base = ROOT / tree
    files = [base] if base.is_file() else [p for p in base.rglob("*") if p.suffix in (".py", ".rs", ".md", ".pyi")
                                           and "target" not in p.parts]
    missing = set()
    for f in files:
        for ref in DOC_REF.findall(f.read_text(encoding="utf-8", errors="replace")):
            if ref.startswith("../shared/") or ref.startswith("spec/") or not (ROOT / ref).exists():
                missing.add(f"{f.relative_to(ROOT)}: {ref}")
    assert sorted(missing) == []
