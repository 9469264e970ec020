"""The architecture, read from the source with ``ast`` (only the names of the built-in systems are imported).

The rules are the table below, written once. The import graph holds every
``import`` and ``from ... import`` of the packages ``stchaos``, ``solvers`` and
``analysis``, at module level and inside functions alike (a lazy import is
still a dependency), with relative imports resolved and ``from pkg import
name`` resolved to the submodule ``pkg.name`` when there is one. Dynamic
imports (``importlib.import_module("...")`` strings, such as the lazy exports
of ``stchaos/__init__.py`` and the command loader of ``stchaos/cli``) are not
imports here.
"""

from __future__ import annotations

import ast
from functools import lru_cache
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("stchaos", "solvers", "analysis")

# --- the rules ------------------------------------------------------------------------------------------------
#
# 1. No import cycles between modules (any of the three packages).
# 2. The lower tier: solvers and analysis import nothing from stchaos and nothing from each other, except that
#    solvers may import CORRELATED, a leaf (statistics of correlated samples: numpy/math only, nothing from the
#    three packages, and neither does the package __init__ that importing it runs).
# 3. Only the command line imports the command line: no module outside stchaos/cli/ imports stchaos.cli, except
#    stchaos.__main__ (the ``python -m stchaos`` shim that calls stchaos.cli.main).
# 4. Layers inside stchaos, bottom to top. Each rule constrains the stchaos modules a layer may import (solvers and
#    analysis are below all of them); a module may always import its own layer. "only": everything else in stchaos
#    is forbidden; "not": these are forbidden, the rest allowed. "stchaos" alone is the package's __init__
#    (__version__, lazy exports), at the bottom with errors and results.
# 5. No model name compared in generic code: outside MODEL_CODE, no ==, !=, in, not in (or match case) against a
#    string constant naming a built-in system (stchaos.models.systems.SYSTEMS), and no sys.modules lookups.

LOWER_TIER = ("solvers", "analysis")
CORRELATED = "analysis.correlated"
CLI = "stchaos.cli"
CLI_IMPORTERS_ALLOWED = ("stchaos.__main__",)
BOTTOM = ("stchaos", "stchaos.errors", "stchaos.results", "stchaos.provenance")
LAYERS = {
    "stchaos.errors": ("only", BOTTOM),
    "stchaos.results": ("only", BOTTOM),
    "stchaos.provenance": ("only", ("stchaos",)),
    "stchaos.models": ("only", BOTTOM),
    "stchaos.storage": ("only", BOTTOM + ("stchaos.models",)),
    "stchaos.run": ("not", ("stchaos.elastomer", "stchaos.plots", "stchaos.cli")),
    "stchaos.elastomer": ("not", ("stchaos.plots", "stchaos.cli")),
    "stchaos.plots": ("not", ("stchaos.cli",)),
}
# generic code: every source file of these directories (relative to the repository root) ...
GENERIC_CODE = ("stchaos", "solvers", "analysis")
# ... except these, where a model may know its own name
MODEL_CODE = ("stchaos/models", "stchaos/elastomer")


# --- the graph ------------------------------------------------------------------------------------------------

def _within(name: str, prefix: str) -> bool:
    """``name`` is the module ``prefix`` or inside it; the bare root package "stchaos" matches only itself."""
    if prefix == "stchaos":
        return name == "stchaos"
    return name == prefix or name.startswith(prefix + ".")


@lru_cache(maxsize=None)
def modules() -> dict[str, Path]:
    """Module name -> source file, for every module of the three packages."""
    out = {}
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


def _is_package(name: str) -> bool:
    return modules()[name].name == "__init__.py"


def _ours(name: str) -> bool:
    return name.split(".")[0] in PACKAGES


def _resolve(name: str) -> str | None:
    """The module an import of ``name`` loads: ``name`` itself, else its longest existing prefix (an import of
    a name that is no module; :func:`test_every_import_of_the_packages_names_an_existing_module` reports it)."""
    parts = name.split(".")
    while parts:
        candidate = ".".join(parts)
        if candidate in modules():
            return candidate
        parts.pop()
    return None


@lru_cache(maxsize=None)
def imports() -> dict[str, list[tuple[str | None, int, str]]]:
    """Module -> ``[(target, lineno, written)]``, one per import of a module of the three packages.

    ``written`` is the dotted name the import asks for (relative imports resolved; ``pkg.name`` for ``from pkg
    import name`` when that is a submodule, else ``pkg``), ``target`` the module that loads (:func:`_resolve`).
    """
    out = {}
    for mod, path in modules().items():
        tree = ast.parse(path.read_text(), filename=str(path))
        package = mod if _is_package(mod) else mod.rpartition(".")[0]
        found = []
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                for alias in node.names:
                    if _ours(alias.name):
                        found.append((alias.name, node.lineno))
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")
                    base = base[: len(base) - (node.level - 1)]
                    base_name = ".".join(base + ([node.module] if node.module else []))
                else:
                    base_name = node.module
                if not _ours(base_name):
                    continue
                for alias in node.names:
                    sub = f"{base_name}.{alias.name}"
                    # ``from pkg import submodule`` loads the submodule; ``from module import name`` the module
                    found.append((sub if sub in modules() else base_name, node.lineno))
        found = sorted(set(found), key=lambda f: (f[1], f[0]))  # one entry per name and line, in line order
        out[mod] = [(_resolve(written), lineno, written) for written, lineno in found]
    return out


def graph() -> dict[str, set[str]]:
    """Module -> the modules of the three packages it imports (self-imports left out)."""
    return {mod: {t for t, _, _ in imps if t is not None and t != mod} for mod, imps in imports().items()}


def strongly_connected_components(g: dict[str, set[str]]) -> list[list[str]]:
    """Tarjan's algorithm, iterative; the components with more than one module, each sorted."""
    index, low, on_stack, stack, comps = {}, {}, set(), [], []
    counter = 0
    for root in sorted(g):
        if root in index:
            continue
        work = [(root, iter(sorted(g[root])))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            advanced = False
            for child in children:
                if child not in index:
                    index[child] = low[child] = counter
                    counter += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(g.get(child, ())))))
                    advanced = True
                    break
                if child in on_stack:
                    low[node] = min(low[node], index[child])
            if advanced:
                continue
            work.pop()
            if work:
                parent = work[-1][0]
                low[parent] = min(low[parent], low[node])
            if low[node] == index[node]:
                comp = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    comp.append(member)
                    if member == node:
                        break
                if len(comp) > 1:
                    comps.append(sorted(comp))
    return sorted(comps)


def _where(mod: str, lineno: int) -> str:
    return f"{modules()[mod].relative_to(ROOT)}:{lineno}"


def _violations(source_filter, target_filter) -> list[str]:
    """``file:line: module imports target`` for every import from a module passing ``source_filter`` of a module
    that ``target_filter(source, target)`` rejects."""
    out = []
    for mod, imps in sorted(imports().items()):
        if not source_filter(mod):
            continue
        for target, lineno, written in imps:
            if target is not None and target != mod and not target_filter(mod, target):
                out.append(f"{_where(mod, lineno)}: {mod} imports {written}")
    return out


# --- the graph builder itself ---------------------------------------------------------------------------------

def test_the_graph_sees_the_packages_and_lazy_imports():
    """A check of the checker: every package is there, and imports inside functions count."""
    mods = modules()
    assert {"stchaos", "stchaos.cli", "solvers", "analysis", "stchaos.errors"} <= set(mods)
    g = graph()
    # stchaos.cli's subcommands import their machinery inside run(): the graph must see those edges
    assert any(_within(t, "stchaos.run") for m in mods if _within(m, "stchaos.cli.commands") for t in g[m])
    # and the scc finder finds a constructed cycle
    assert strongly_connected_components({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_every_import_of_the_packages_names_an_existing_module():
    """An import of a module that does not exist (a stale path after a move) fails only when that line runs."""
    missing = []
    for mod, imps in sorted(imports().items()):
        for target, lineno, written in imps:
            if written not in modules():  # (for ``from module import name``, written is the module)
                missing.append(f"{_where(mod, lineno)}: {written}")
    assert not missing, "imports of modules that do not exist:\n" + "\n".join(missing)


# --- rule 1 ---------------------------------------------------------------------------------------------------

def test_no_import_cycles():
    cycles = strongly_connected_components(graph())
    assert not cycles, "import cycles (strongly connected components of the import graph):\n" + "\n".join(
        "  " + " <-> ".join(c) for c in cycles)


# --- rule 2 ---------------------------------------------------------------------------------------------------

def test_solvers_and_analysis_import_neither_stchaos_nor_each_other():
    def allowed(source, target):
        own, other = source.split(".")[0], target.split(".")[0]
        if other == own:
            return True
        return own == "solvers" and target == CORRELATED  # stchaos, and the other tier, are forbidden

    bad = _violations(lambda m: m.split(".")[0] in LOWER_TIER, allowed)
    assert not bad, "the lower tier imports stchaos or across solvers/analysis:\n" + "\n".join(bad)


def test_the_correlated_statistics_are_a_leaf():
    """The one module solvers may import from analysis imports nothing of the three packages (it would drag
    them into solvers), and neither does analysis/__init__.py, which importing it runs."""
    users = [m for m, deps in graph().items() if CORRELATED in deps and m.split(".")[0] == "solvers"]
    if CORRELATED not in modules():
        assert not users, f"{users} import {CORRELATED}, which does not exist"
        return
    bad = _violations(lambda m: m in (CORRELATED, CORRELATED.rpartition(".")[0]), lambda s, t: False)
    assert not bad, f"{CORRELATED} must be a leaf:\n" + "\n".join(bad)


# --- rule 3 ---------------------------------------------------------------------------------------------------

def test_only_the_command_line_imports_the_command_line():
    bad = _violations(lambda m: not _within(m, CLI) and m not in CLI_IMPORTERS_ALLOWED,
                      lambda s, t: not _within(t, CLI))
    assert not bad, "modules outside stchaos/cli/ import the command line:\n" + "\n".join(bad)


def test_no_command_imports_another_command():
    """What two subcommands share lives in stchaos/cli/common.py (or below), not in one of them."""
    commands = CLI + ".commands"
    bad = _violations(lambda m: _within(m, commands) and m != commands,
                      lambda s, t: not _within(t, commands) or t == commands)
    assert not bad, "subcommands import each other:\n" + "\n".join(bad)


# --- rule 4 ---------------------------------------------------------------------------------------------------

def test_the_layers_of_stchaos():
    def layer_of(mod):
        return next((layer for layer in LAYERS if _within(mod, layer)), None)

    def allowed(source, target):
        if target.split(".")[0] != "stchaos":
            return True
        layer = layer_of(source)
        if _within(target, layer):
            return True
        kind, names = LAYERS[layer]
        inside = any(_within(target, n) for n in names)
        return inside if kind == "only" else not inside

    bad = _violations(lambda m: layer_of(m) is not None, allowed)
    assert not bad, "imports against the layers of stchaos:\n" + "\n".join(bad)


# --- rule 5 ---------------------------------------------------------------------------------------------------

def _generic_sources():
    for top in GENERIC_CODE:
        for path in sorted((ROOT / top).rglob("*.py")):
            rel = path.relative_to(ROOT).as_posix()
            if not any(rel == d or rel.startswith(d + "/") for d in MODEL_CODE):
                yield rel, ast.parse(path.read_text(), filename=rel)


def _system_names() -> set[str]:
    from stchaos.models.systems import SYSTEMS

    return set(SYSTEMS)


def _names_a_system(node, names) -> str | None:
    if isinstance(node, ast.Constant) and isinstance(node.value, str) and node.value in names:
        return node.value
    if isinstance(node, (ast.Tuple, ast.List, ast.Set)):
        return next((n for n in (_names_a_system(e, names) for e in node.elts) if n), None)
    return None


def test_no_model_name_is_compared_in_generic_code():
    names = _system_names()
    assert {"lorenz63", "elastomer", "ks"} <= names
    ops = (ast.Eq, ast.NotEq, ast.In, ast.NotIn)
    found = []
    for rel, tree in _generic_sources():
        for node in ast.walk(tree):
            if isinstance(node, ast.Compare):
                sides = [node.left, *node.comparators]
                for i, op in enumerate(node.ops):
                    if isinstance(op, ops):
                        hit = _names_a_system(sides[i], names) or _names_a_system(sides[i + 1], names)
                        if hit:
                            found.append(f"{rel}:{node.lineno}: {ast.unparse(node)}")
                            break
            elif isinstance(node, ast.MatchValue) and _names_a_system(node.value, names):
                found.append(f"{rel}:{node.lineno}: case {ast.unparse(node.value)}")
    assert not found, ("generic code compares with the name of a built-in system (ask the system for the "
                       "property instead):\n" + "\n".join(found))


def test_no_sys_modules_lookups_in_generic_code():
    found = []
    for rel, tree in _generic_sources():
        for node in ast.walk(tree):
            if (isinstance(node, ast.Attribute) and node.attr == "modules"
                    and isinstance(node.value, ast.Name) and node.value.id == "sys"):
                found.append(f"{rel}:{node.lineno}: {ast.unparse(node)}")
            elif isinstance(node, ast.ImportFrom) and node.module == "sys" and any(
                    a.name == "modules" for a in node.names):
                found.append(f"{rel}:{node.lineno}: from sys import modules")
    assert not found, "generic code looks modules up in sys.modules:\n" + "\n".join(found)
