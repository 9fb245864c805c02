#!/usr/bin/env python3
"""The house check (issue 22): files over 800 lines, functions over 150 lines,
and import cycles between top-level modules of src/ and between the
submodules inside one, from the `crate::` and `super::` paths of the code
(comments skipped). Run: scripts/house-check.sh [src]"""
import os, re, sys
from collections import defaultdict

SRC = sys.argv[1] if len(sys.argv) > 1 else "src"
FILE_MAX, FN_MAX = 800, 150

def strip(text):
    """The text with comments, strings and char literals blanked (newlines kept)."""
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            i = j
            continue
        if text.startswith("/*", i):
            depth, j = 1, i + 2
            while j < n and depth:
                if text.startswith("/*", j): depth += 1; j += 2
                elif text.startswith("*/", j): depth -= 1; j += 2
                else: j += 1
            out.append("\n" * text.count("\n", i, j)); i = j
            continue
        m = re.match(r'b?r(#*)"', text[i:i + 10])
        if m and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == "_")):
            end = '"' + m.group(1)
            j = text.find(end, i + len(m.group(0)))
            j = n if j < 0 else j + len(end)
            out.append('""' + "\n" * text.count("\n", i, j)); i = j
            continue
        if c == '"':
            j = i + 1
            while j < n and text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            out.append('""' + "\n" * text.count("\n", i, j)); i = j + 1
            continue
        if c == "'":
            m = re.match(r"'(\\.[^']*|[^\\'])'", text[i:i + 12])
            if m:
                out.append("' '"); i += len(m.group(0)); continue
        out.append(c); i += 1
    return "".join(out)

def module_of(path):
    rel = os.path.relpath(path, SRC)[:-3].split(os.sep)
    if rel[-1] == "mod": rel = rel[:-1]
    if rel in (["lib"], ["main"]): return []
    return rel

files = []
for root, _, names in os.walk(SRC):
    for f in names:
        if f.endswith(".rs"): files.append(os.path.join(root, f))
files.sort()

print(f"== files over {FILE_MAX} lines")
for f in files:
    n = sum(1 for _ in open(f, encoding="utf-8"))
    if n > FILE_MAX: print(f"{n:6d} {f}")

print(f"== functions over {FN_MAX} lines")
fn_re = re.compile(r"\bfn\s+([A-Za-z_][A-Za-z0-9_]*)")
long_fns = []
for f in files:
    s = strip(open(f, encoding="utf-8").read())
    for m in fn_re.finditer(s):
        # the body: first '{' after the signature at paren depth 0, unless a ';' comes first
        j, depth = m.end(), 0
        while j < len(s):
            ch = s[j]
            if ch in "([": depth += 1
            elif ch in ")]": depth -= 1
            elif ch == ";" and depth == 0: j = -1; break
            elif ch == "{" and depth == 0: break
            j += 1
        if j < 0 or j >= len(s): continue
        start_line = s.count("\n", 0, m.start()) + 1
        k, d = j, 0
        while k < len(s):
            if s[k] == "{": d += 1
            elif s[k] == "}":
                d -= 1
                if d == 0: break
            k += 1
        lines = s.count("\n", m.start(), k) + 1
        if lines > FN_MAX:
            long_fns.append((lines, f"{f}:{start_line} {m.group(1)}"))
for n, w in sorted(long_fns, reverse=True): print(f"{n:6d} {w}")

def refs(s, mod):
    """Absolute module paths (lists) a file's code names."""
    out = []
    def group(body, prefix):
        depth, item, items = 0, "", []
        for ch in body:
            if ch == "{": depth += 1
            elif ch == "}": depth -= 1
            if ch == "," and depth == 0: items.append(item); item = ""
            else: item += ch
        items.append(item)
        for it in items:
            it = it.strip()
            if not it: continue
            head = re.match(r"[A-Za-z_][A-Za-z0-9_]*(::[A-Za-z_][A-Za-z0-9_]*)*", it)
            if head: out.append(prefix + head.group(0).split("::"))
            g = re.search(r"::\{", it)
            if g and head and it[:g.start()] == head.group(0):
                inner = it[g.end():it.rfind("}")]
                group(inner, prefix + head.group(0).split("::"))
    for m in re.finditer(r"\b(crate|super)((?:::super)*)::(\{|[A-Za-z_])", s):
        if m.group(1) == "crate": prefix = []
        else:
            ups = 1 + m.group(2).count("super")
            prefix = mod[:len(mod) - ups] if ups <= len(mod) else []
        if m.group(3) == "{":
            d, k = 1, m.end()
            while k < len(s) and d:
                if s[k] == "{": d += 1
                elif s[k] == "}": d -= 1
                k += 1
            group(s[m.end():k - 1], prefix)
        else:
            p = re.match(r"[A-Za-z_][A-Za-z0-9_]*(::[A-Za-z_][A-Za-z0-9_]*)*", s[m.end() - 1:])
            out.append(prefix + p.group(0).split("::"))
    return out

modules = {tuple(module_of(f)) for f in files}
edges = defaultdict(set)  # (parent tuple) -> {(a,b)} edges among its children
for f in files:
    mod = module_of(f)
    if not mod: continue
    s = strip(open(f, encoding="utf-8").read())
    # skip #[cfg(test)] mod tests { ... } bodies: tests may reach anywhere
    t = re.search(r"#\[cfg\(test\)\]\s*mod\s+\w+\s*\{", s)
    if t: s = s[:t.start()]
    for r in refs(s, mod):
        # the deepest module prefix of r (drop item names)
        while r and tuple(r) not in modules: r = r[:-1]
        if not r: continue
        # the common parent; an edge between the two children under it
        k = 0
        while k < min(len(mod), len(r)) and mod[k] == r[k]: k += 1
        if k < len(mod) and k < len(r):
            edges[tuple(mod[:k])].add((mod[k], r[k]))

def cycles(es):
    g = defaultdict(set)
    for a, b in es: g[a].add(b)
    # strongly connected components (Tarjan)
    idx, low, st, on, comps, c = {}, {}, [], set(), [], [0]
    def sc(v):
        idx[v] = low[v] = c[0]; c[0] += 1; st.append(v); on.add(v)
        for w in g[v]:
            if w not in idx: sc(w); low[v] = min(low[v], low[w])
            elif w in on: low[v] = min(low[v], idx[w])
        if low[v] == idx[v]:
            comp = []
            while True:
                w = st.pop(); on.discard(w); comp.append(w)
                if w == v: break
            if len(comp) > 1: comps.append(sorted(comp))
    sys.setrecursionlimit(10000)
    for v in list(g):
        if v not in idx: sc(v)
    return comps

print("== import cycles (strongly connected modules under one parent)")
found = 0
for parent in sorted(edges):
    for comp in cycles(edges[parent]):
        found += 1
        where = "::".join(parent) or "crate"
        pairs = sorted(f"{a}->{b}" for a, b in edges[parent] if a in comp and b in comp)
        print(f"{where}: {{{', '.join(comp)}}}  edges: {', '.join(pairs)}")
print(f"== {found} cycle(s), {len(long_fns)} long function(s)")
