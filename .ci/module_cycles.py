#!/usr/bin/env python3
"""Fails when the files of a crate import each other in a circle. Builds, per crate under
crates/, the graph of which module file refers to which (`crate::a::b`, `super::x`, re-exports of
lib.rs resolved to their module) and prints its strongly connected components of size > 1."""
import os, re, sys, collections
root = sys.argv[1] if len(sys.argv) > 1 else "crates"
def modpath(crate_src, f):
    rel = os.path.relpath(f, crate_src)[:-3]
    parts = rel.split(os.sep)
    if parts[-1] in ("lib", "main", "mod"):
        parts = parts[:-1]
    return tuple(parts)
bad = 0
for crate in sorted(os.listdir(root)):
    src = os.path.join(root, crate, "src")
    if not os.path.isdir(src): continue
    files = {}
    for d, _, fs in os.walk(src):
        for f in fs:
            if f.endswith(".rs"):
                p = os.path.join(d, f); files[modpath(src, p)] = p
    mods = set(files)
    reexp = {}
    for m0, p0 in files.items():
        t0 = re.sub(r"//[^\n]*", "", open(p0).read())
        for mm in re.finditer(r"\bpub use (?:self::|crate::)?([a-z_0-9]+)::\{([^}]*)\}", t0):
            for item in mm.group(2).split(","):
                item = item.strip().split(" as ")[-1].split("::")[-1]
                if item: reexp[m0 + (item,)] = m0 + (mm.group(1),)
        for mm in re.finditer(r"\bpub use (?:self::|crate::)?([a-z_0-9]+)::([A-Za-z_0-9]+)\s*;", t0):
            reexp[m0 + (mm.group(2),)] = m0 + (mm.group(1),)
    def resolve(path):
        path = tuple(path)
        for n in range(len(path), 0, -1):
            if path[:n] in reexp: return reexp[path[:n]]
        # longest prefix that is a module file
        for n in range(len(path), -1, -1):
            if tuple(path[:n]) in mods: return tuple(path[:n])
        return ()
    g = collections.defaultdict(set)
    for m, p in files.items():
        text = open(p).read()
        text = re.sub(r"//[^\n]*", "", text)
        # strip #[cfg(test)] mod tests { ... } roughly: cut from '#[cfg(test)]' at line start to end
        text = re.split(r"\n#\[cfg\(test\)\]\s*\nmod tests", text)[0]
        refs = set()
        for mm in re.finditer(r"\bcrate((?:::[A-Za-z_][A-Za-z0-9_]*)+)(::\{([^}]*)\})?", text):
            base = tuple(mm.group(1).split("::")[1:])
            if mm.group(3) is None:
                refs.add(base)
            else:  # use crate::a::b::{x, y::z}: one reference per item
                for item in mm.group(3).split(","):
                    item = item.strip().split(" as ")[0]
                    if item:
                        refs.add(base + tuple(p for p in item.split("::") if p != "self"))
        for mm in re.finditer(r"\b((?:super::)+)((?:[A-Za-z_][A-Za-z0-9_]*::)*[A-Za-z_][A-Za-z0-9_]*)", text):
            up = mm.group(1).count("super")
            base = m[:len(m)-up] if up <= len(m) else ()
            refs.add(base + tuple(mm.group(2).split("::")))
        for mm in re.finditer(r"\b((?:super::)+)((?:[A-Za-z_][A-Za-z0-9_]*::)*)\{([^}]*)\}", text):
            up = mm.group(1).count("super")
            base = (m[:len(m)-up] if up <= len(m) else ()) + tuple(x for x in mm.group(2).split("::") if x)
            for item in mm.group(3).split(","):
                item = item.strip().split(" as ")[0]
                if item:
                    refs.add(base + tuple(x for x in item.split("::") if x != "self"))
        # grouped imports: use crate::{a, b::c}
        for mm in re.finditer(r"\buse crate::\{([^}]*)\}", text):
            for item in mm.group(1).split(","):
                item = item.strip()
                if item: refs.add(tuple(item.split("::")))
        # paths relative to this module: `child::item` for a child declared with `mod child;`
        for child in re.findall(r"^\s*(?:pub(?:\([a-z]+\))?\s+)?mod\s+([a-z_0-9]+)\s*;", text, re.M):
            if re.search(r"(?<![:\w])" + child + r"::", text):
                refs.add(m + (child,))
        for r in refs:
            t = resolve(r)
            if t != m and t != () and t in mods:
                # a reference to the crate root re-export resolves to lib (): ignore
                g[m].add(t)
    # parent->child via `mod x;` declarations are not edges (module tree), but child->parent uses are.
    # Tarjan
    index = {}; low = {}; st = []; on = set(); sccs = []; i = [0]
    def sc(v):
        index[v] = low[v] = i[0]; i[0] += 1; st.append(v); on.add(v)
        for w in g[v]:
            if w not in index: sc(w); low[v] = min(low[v], low[w])
            elif w in on: low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            c = []
            while True:
                w = st.pop(); on.discard(w); c.append(w)
                if w == v: break
            if len(c) > 1: sccs.append(c)
    sys.setrecursionlimit(10000)
    for v in list(files):
        if v not in index: sc(v)
    for c in sccs:
        bad += 1
        print(f"{crate}: cycle among", sorted("::".join(x) for x in c))
print("cycles:", bad)
sys.exit(1 if bad else 0)
