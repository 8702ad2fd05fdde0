#!/usr/bin/env python3
"""Fail on an import outside the layer graph that src/lib.rs states, or on a cycle.

The allowed graph is the ```text block under `## Layers` in src/lib.rs's module doc: one line a
top-level module, `name -> a, b, c`, `(nothing)` or `any`; `#` starts a comment. Every
top-level module must have a line, and the stated graph must itself be free of cycles.

Reads every `crate::<module>` path in src/ (use lines and inline paths; comments skipped) and
builds two graphs: between the top-level modules (src/<top>/ or src/<top>.rs), and between the
modules inside each top-level one (src/<top>/<sub>..., from `crate::<top>::<sub>` and
`super::<sub>` paths). Prints the imports found, every one outside the stated graph (with the
file and line) and every cycle (a strongly connected set of more than one module); exits 1 if
there is any. No arguments; run from anywhere.
"""
import re
import sys
from pathlib import Path

SRC = Path(__file__).resolve().parent.parent / 'src'
PATH = re.compile(r'\b(crate|super)::([a-z_][a-z0-9_]*)(?:::([a-z_][a-z0-9_]*))?')


def code_lines(path):
    """(line number, code) of each line that is not a comment."""
    for n, line in enumerate(path.read_text().splitlines(), 1):
        s = line.strip()
        if s.startswith('//'):
            continue
        yield n, (line.split('//')[0] if '"' not in line else line)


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


def stated_graph(tops):
    """The allowed imports that src/lib.rs states: {module: set of modules}."""
    lines = (SRC / 'lib.rs').read_text().splitlines()
    doc = [l[3:].strip() if l.startswith('//!') else None for l in lines]
    try:
        start = doc.index('## Layers')
        fence = doc.index('```text', start)
        end = doc.index('```', fence + 1)
    except ValueError:
        sys.exit('src/lib.rs: no ```text block under `## Layers` stating the import graph')
    graph = {}
    for n, line in enumerate(doc[fence + 1:end], fence + 2):
        line = line.split('#')[0].strip()
        if not line:
            continue
        m = re.fullmatch(r'([a-z_]+)\s*->\s*(.+)', line)
        if not m:
            sys.exit(f'src/lib.rs:{n}: not `module -> a, b` nor `(nothing)` nor `any`: {line}')
        name, rhs = m.group(1), m.group(2).strip()
        if name in graph:
            sys.exit(f'src/lib.rs:{n}: {name} stated twice')
        if rhs == 'any':
            graph[name] = set(tops) - {name}
        elif rhs == '(nothing)':
            graph[name] = set()
        else:
            graph[name] = {x.strip() for x in rhs.split(',')}
    unknown = sorted((set(graph) | set().union(*graph.values())) - set(tops))
    if unknown:
        sys.exit(f'src/lib.rs: the stated graph names modules that do not exist: {unknown}')
    missing = sorted(set(tops) - set(graph))
    if missing:
        sys.exit(f'src/lib.rs: the stated graph has no line for {missing}')
    return graph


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
    allowed = stated_graph(tops)
    top_graph = {t: set() for t in tops}
    outside = {}
    sub_graphs = {}
    for path in sorted(SRC.rglob('*.rs')):
        top, sub = location(path)
        if top is None:
            continue
        for n, line in code_lines(path):
            for kind, first, second in PATH.findall(line):
                if kind == 'crate':
                    if first in tops and first != top:
                        top_graph[top].add(first)
                        if first not in allowed[top]:
                            outside.setdefault((top, first), []).append(
                                f'{path.relative_to(SRC.parent)}:{n}')
                    elif first == top and sub and second and second != sub:
                        sub_graphs.setdefault(top, {}).setdefault(sub, set()).add(second)
                elif sub and first != sub and sibling_of(path, top):
                    # `super::x` in src/<top>/<sub>.rs or src/<top>/<sub>/mod.rs: a sibling.
                    if (SRC / top / f'{first}.rs').exists() or (SRC / top / first).is_dir():
                        sub_graphs.setdefault(top, {}).setdefault(sub, set()).add(first)
    bad = False
    print('top-level modules (the imports found):')
    for t in sorted(top_graph):
        print(f'  {t} -> {", ".join(sorted(top_graph[t])) or "(nothing)"}')
    for (a, b), places in sorted(outside.items()):
        bad = True
        print(f'IMPORT OUTSIDE THE GRAPH of src/lib.rs: {a} -> {b} at {", ".join(places)}')
    for scc in tarjan(allowed):
        bad = True
        print(f'CYCLE in the graph src/lib.rs states: {" <-> ".join(scc)}')
    for scc in tarjan(top_graph):
        bad = True
        print(f'CYCLE between top-level modules: {" <-> ".join(scc)}')
    for top, g in sorted(sub_graphs.items()):
        for scc in tarjan(g):
            bad = True
            print(f'CYCLE inside {top}: {" <-> ".join(scc)}')
    if bad:
        return 1
    print('every import inside the graph of src/lib.rs; no module cycle')
    return 0


if __name__ == '__main__':
    sys.exit(main())
