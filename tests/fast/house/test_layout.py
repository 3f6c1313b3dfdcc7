# SPDX-License-Identifier: GPL-3.0-or-later
"""The house rules, measured on the source: no module over 450 lines, no function over 60, no import
cycle among the package's modules, imports at the top of files (an import inside a function only where
Blender or a heavy optional dependency needs it, with a comment saying why), and no test, tool or
benchmark reaching into a private name of the product."""

from __future__ import annotations

import ast
import os

from support.paths import ROOT

PACKAGES = ("npr_anatomy_addon", "shader_nodes")
MAX_MODULE_LINES = 450
MAX_FUNCTION_LINES = 60
MAX_LOCAL_IMPORTS = 15  # of the project's own modules, inside functions, in all


def _sources(*tops):
    for top in tops:
        for dirpath, dirs, names in os.walk(os.path.join(ROOT, top)):
            dirs[:] = [d for d in dirs if d not in ("__pycache__", "data", "textures")]
            for n in sorted(names):
                if n.endswith(".py"):
                    path = os.path.join(dirpath, n)
                    yield os.path.relpath(path, ROOT), open(path, encoding="utf-8").read()


def _module(rel: str) -> str:
    parts = rel[:-3].split(os.sep)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _absolute(mod: str, is_pkg: bool, node: ast.ImportFrom) -> str:
    if not node.level:
        return node.module or ""
    base = mod.split(".") if is_pkg else mod.split(".")[:-1]
    base = base[: len(base) - (node.level - 1)] if node.level > 1 else base
    return ".".join(base + ([node.module] if node.module else []))


def _type_checking(node: ast.AST) -> bool:
    return isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test)


def _imports(tree: ast.AST):
    """(node, inside a function) for every import, skipping ``if TYPE_CHECKING:`` blocks."""

    def walk(node, in_func):
        for child in ast.iter_child_nodes(node):
            if _type_checking(child):
                continue
            if isinstance(child, (ast.Import, ast.ImportFrom)):
                yield child, in_func
            yield from walk(child, in_func or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)))

    yield from walk(tree, False)


def _own_targets(mod: str, is_pkg: bool, node, known: set) -> list[str]:
    """The project's modules an import statement names (a package's submodule when it names one)."""
    if isinstance(node, ast.Import):
        names = [a.name for a in node.names]
    else:
        base = _absolute(mod, is_pkg, node)
        if base.startswith(PACKAGES) and node.level >= 2 and mod.count(".") < node.level:
            return []
        names = [f"{base}.{a.name}" if f"{base}.{a.name}" in known else base for a in node.names]
    out = []
    for name in names:
        # the repository root as the extension package: ``from ... import shader_nodes``
        name = name.split("..")[-1]
        while name and name not in known:
            name = name.rpartition(".")[0]
        if name:
            out.append(name)
    return out


def _graph():
    files = {_module(rel): (rel, src) for rel, src in _sources(*PACKAGES)}
    known = set(files)
    edges, local = {}, []
    for mod, (rel, src) in files.items():
        tree = ast.parse(src)
        lines = src.splitlines()
        edges[mod] = set()
        for node, in_func in _imports(tree):
            targets = _own_targets(mod, rel.endswith("__init__.py"), node, known)
            if in_func and targets:
                local.append((rel, node.lineno, lines[node.lineno - 1].strip(), lines[node.lineno - 2].strip()))
            edges[mod].update(t for t in targets if t != mod)  # inside a function or not: a dependency
    return files, edges, local


def test_no_module_over_450_lines_and_no_function_over_60():
    long_modules, long_functions = [], []
    for rel, src in _sources(*PACKAGES):
        n = len(src.splitlines())
        if n > MAX_MODULE_LINES:
            long_modules.append(f"{rel}: {n} lines")
        for node in ast.walk(ast.parse(src)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                length = node.end_lineno - node.lineno + 1
                if length > MAX_FUNCTION_LINES:
                    long_functions.append(f"{rel}:{node.lineno} {node.name}: {length} lines")
    assert not long_modules and not long_functions, long_modules + long_functions


def test_no_import_cycles():
    _, edges, _ = _graph()
    cycles, state = [], {}

    def visit(mod, stack):
        state[mod] = "open"
        for dep in sorted(edges.get(mod, ())):
            if state.get(dep) == "open":
                cycles.append(" -> ".join(stack[stack.index(dep) :] + [dep]))
            elif dep not in state:
                visit(dep, stack + [dep])
        state[mod] = "done"

    for mod in sorted(edges):
        if mod not in state:
            visit(mod, [mod])
    # a package's __init__ importing its own modules is no cycle of meaning; anything else is
    real = [
        c
        for c in cycles
        if not all(
            p == c.split(" -> ")[0].rpartition(".")[0] or p.startswith(c.split(" -> ")[0]) for p in c.split(" -> ")[1:]
        )
    ]
    assert not real, real


def test_imports_inside_functions_are_few_and_say_why():
    _, _, local = _graph()
    unexplained = [
        f"{rel}:{line} {text}" for rel, line, text, above in local if "#" not in text and not above.startswith("#")
    ]
    assert len(local) <= MAX_LOCAL_IMPORTS, [f"{rel}:{line} {text}" for rel, line, text, _ in local]
    assert not unexplained, unexplained


def test_no_test_tool_or_benchmark_imports_a_private_name_of_the_product():
    private = []
    for rel, src in _sources("tests", "tools", "bench"):
        for node in ast.walk(ast.parse(src)):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith(PACKAGES):
                private += [
                    f"{rel}:{node.lineno} {node.module}.{a.name}"
                    for a in node.names
                    if a.name.startswith("_") and not a.name.endswith("__")
                ]
                if any(
                    part.startswith("_") and part not in ("__main__", "__init__") for part in node.module.split(".")
                ):
                    private.append(f"{rel}:{node.lineno} {node.module}")
    assert not private, private
