"""No import cycle among the modules of src/ and verification/.

Every import statement (top level or inside a function) is read with ``ast`` and resolved to the
project modules it loads: ``import a.b`` loads a.b; ``from a import b`` loads a.b when that is a
module, else a (its ``__init__``). A package's own ``__init__`` being run before its submodules
is Python's order, not an edge. A function-level import that closes a cycle is a cycle all the
same: it hides the dependency from the reader and from the import order.
"""

from __future__ import annotations

import ast
from pathlib import Path


ROOT = Path(__file__).resolve().parents[1]
TREES = {"deafm": ROOT / "src" / "deafm", "deafm_rom": ROOT / "src" / "deafm_rom",
         "deafm_fe": ROOT / "src" / "deafm_fe", "verification": ROOT / "verification"}

#: the ROM modules once held together by function-level imports (rom <-> integrate <-> periodic);
#: the equations are now written once in deafm_rom.equations, which imports none of them
ROM_CYCLE_MODULES = {"deafm_rom.rom", "deafm_rom.integrate", "deafm_rom.periodic"}


def modules() -> dict[str, Path]:
    out = {}
    for pkg, top in TREES.items():
        for path in top.rglob("*.py"):
            parts = [pkg, *path.relative_to(top).with_suffix("").parts]
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


def imports_of(name: str, path: Path, known) -> set[str]:
    """The project modules ``name`` (at ``path``) imports, anywhere in its body."""
    is_pkg = path.name == "__init__.py"
    here = name if is_pkg else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name in known}
        elif isinstance(node, ast.ImportFrom):
            base = here
            for _ in range(node.level - 1):
                base = base.rpartition(".")[0]
            mod = (f"{base}.{node.module}" if node.module else base) if node.level else node.module
            for a in node.names:
                sub = f"{mod}.{a.name}"
                if sub in known:
                    out.add(sub)
                elif mod in known:
                    out.add(mod)
    out.discard(name)
    return out


def import_graph() -> dict[str, set[str]]:
    mods = modules()
    return {m: imports_of(m, p, mods) for m, p in mods.items()}


def cycles(graph) -> list[set[str]]:
    """The strongly connected components of more than one module (Tarjan, iterative)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter[0]
        counter[0] += 1
        stack.append(root)
        on.add(root)
        while work:
            v, it = work[-1]
            w = next(it, None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = counter[0]
                    counter[0] += 1
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                elif w in on:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                comp = set()
                while True:
                    w = stack.pop()
                    on.discard(w)
                    comp.add(w)
                    if w == v:
                        break
                if len(comp) > 1:
                    out.append(comp)
    return out


def test_scanner_resolves_relative_lazy_and_submodule_imports(tmp_path):
    p = tmp_path / "m.py"
    p.write_text("from . import b\nfrom .c import f\ndef g():\n    import pkg.d\n    from pkg import e\n")
    known = {"pkg", "pkg.b", "pkg.c", "pkg.d", "pkg.m"}
    assert imports_of("pkg.m", p, known) == {"pkg.b", "pkg.c", "pkg.d", "pkg"}


def test_cycle_finder_finds_a_three_cycle_and_nothing_else():
    g = {"a": {"b"}, "b": {"c"}, "c": {"a", "d"}, "d": set(), "e": {"d"}}
    assert cycles(g) == [{"a", "b", "c"}]


def test_no_import_cycle_but_the_rom_equations():
    found = [sorted(c) for c in cycles(import_graph()) if not c <= ROM_CYCLE_MODULES]
    assert not found, f"import cycles: {found}"


def test_no_rom_equations_cycle():
    found = [sorted(c) for c in cycles(import_graph()) if c <= ROM_CYCLE_MODULES]
    assert not found, f"import cycles: {found}"
