#!/usr/bin/env python3
"""Fail on a dependency cycle between the crate's modules.

Reads every `crate::<module>` path in src/ (use lines and inline paths; comments skipped) and
builds two graphs: between the top-level modules (src/<top>/ or src/<top>.rs), and between the
modules inside each top-level one (src/<top>/<sub>..., from `crate::<top>::<sub>` and
`super::<sub>` paths). Prints each graph's edges and every cycle (a strongly connected set of
more than one module); exits 1 if there is one. No arguments; run from anywhere.
"""
import re
import sys
from pathlib import Path

SRC = Path(__file__).resolve().parent.parent / 'src'
PATH = re.compile(r'\b(crate|super)::([a-z_][a-z0-9_]*)(?:::([a-z_][a-z0-9_]*))?')


def code_lines(path):
    for line in path.read_text().splitlines():
        s = line.strip()
        if s.startswith('//'):
            continue
        yield line.split('//')[0] if '"' not in line else line


def location(path):
    """(top-level module, sub-module or None) of a source file."""
    rel = path.relative_to(SRC).with_suffix('')
    parts = list(rel.parts)
    if parts[-1] == 'mod':
        parts.pop()
    if not parts or parts[0] in ('lib', 'main'):
        return None, None
    return parts[0], (parts[1] if len(parts) > 1 else None)


def sibling_of(path, top):
    """Whether `super::` in `path` names the top-level module `top`."""
    return (path.parent == SRC / top and path.stem != 'mod') or \
        (path.stem == 'mod' and path.parent.parent == SRC / top)


def tarjan(graph):
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            scc = []
            while True:
                w = stack.pop()
                on.discard(w)
                scc.append(w)
                if w == v:
                    break
            if len(scc) > 1:
                out.append(sorted(scc))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def main():
    tops = {p.stem if p.is_file() else p.name
            for p in SRC.iterdir() if p.suffix == '.rs' or p.is_dir()} - {'lib', 'main'}
    top_graph = {t: set() for t in tops}
    sub_graphs = {}
    for path in sorted(SRC.rglob('*.rs')):
        top, sub = location(path)
        if top is None:
            continue
        for line in code_lines(path):
            for kind, first, second in PATH.findall(line):
                if kind == 'crate':
                    if first in tops and first != top:
                        top_graph[top].add(first)
                    elif first == top and sub and second and second != sub:
                        sub_graphs.setdefault(top, {}).setdefault(sub, set()).add(second)
                elif sub and first != sub and sibling_of(path, top):
                    # `super::x` in src/<top>/<sub>.rs or src/<top>/<sub>/mod.rs: a sibling.
                    if (SRC / top / f'{first}.rs').exists() or (SRC / top / first).is_dir():
                        sub_graphs.setdefault(top, {}).setdefault(sub, set()).add(first)
    bad = False
    print('top-level modules:')
    for t in sorted(top_graph):
        print(f'  {t} -> {", ".join(sorted(top_graph[t])) or "(nothing)"}')
    for scc in tarjan(top_graph):
        bad = True
        print(f'CYCLE between top-level modules: {" <-> ".join(scc)}')
    for top, g in sorted(sub_graphs.items()):
        for scc in tarjan(g):
            bad = True
            print(f'CYCLE inside {top}: {" <-> ".join(scc)}')
    if bad:
        return 1
    print('no module cycle')
    return 0


if __name__ == '__main__':
    sys.exit(main())
