#!/usr/bin/env python3
"""The import graph of src/: which file imports which, and its circles.

    python3 scripts/check-imports.py [--rules]

Reads every `use` (and every inline `crate::…` / `super::…` path) of the library's files
under src/ and of each program's under src/bin/<name>/ (a crate of its own), maps
each path to the file of the module it names, and reports every import circle (a strongly
connected set of files). With --rules it also checks the layout's rules: the model layer
(src/fmu) names no FMI edition, and src/fmi2 and src/fmi3 import nothing of each other.
Test modules (files only compiled under #[cfg(test)]: *tests.rs, test_*.rs) and doc comments
are not imports. Exits 1 if anything is found.
"""
import os
import re
import sys

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "src")
ROOT = os.path.normpath(ROOT)


def module_files(root):
    """Module path (tuple) -> file, for the crate whose root folder is `root` (the library's
    src/ without src/bin, or a program's folder under src/bin)."""
    files = {}
    for dirpath, dirnames, filenames in os.walk(root):
        rel = os.path.relpath(dirpath, root)
        if root == ROOT and rel.split(os.sep)[0] == "bin":
            continue
        for f in filenames:
            if not f.endswith(".rs"):
                continue
            parts = [] if rel == "." else rel.split(os.sep)
            name = f[:-3]
            if name in ("lib", "mod", "main"):
                mod = tuple(parts)
            else:
                mod = tuple(parts + [name])
            files[mod] = os.path.join(dirpath, f)
    return files


def is_test_file(path):
    base = os.path.basename(path)
    return base.endswith("tests.rs") or base.startswith("test_")


def strip_comments(text):
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    return "\n".join(line.split("//")[0] if not line.lstrip().startswith("//") else ""
                     for line in text.split("\n"))


def strip_test_modules(text):
    """Drops `#[cfg(test)] mod name { … }` blocks (balanced braces)."""
    out = []
    i = 0
    pat = re.compile(r"#\[cfg\(test\)\]\s*(pub(\([^)]*\))?\s+)?mod\s+\w+\s*\{")
    while True:
        m = pat.search(text, i)
        if not m:
            out.append(text[i:])
            break
        out.append(text[i:m.start()])
        depth = 1
        j = m.end()
        while j < len(text) and depth:
            if text[j] == "{":
                depth += 1
            elif text[j] == "}":
                depth -= 1
            j += 1
        i = j
    return "".join(out)


def use_paths(text):
    """Every path a file names: the trees of `use` items and inline crate::/super:: paths."""
    paths = []
    for m in re.finditer(r"\buse\s+([^;]+);", text):
        paths.extend(expand(m.group(1).strip()))
    for m in re.finditer(r"(?<![\w:])((?:crate|super)(?:::\w+)+)", text):
        paths.append(m.group(1))
    return paths


def expand(tree):
    """`a::{b, c::{d}}` -> [a::b, a::c::d] (roughly: enough for module resolution)."""
    tree = re.sub(r"\s+", "", tree)
    m = re.match(r"^(.*?)::\{(.*)\}$", tree)
    if not m:
        return [tree.split(" as ")[0]]
    prefix, inner = m.group(1), m.group(2)
    items, depth, cur = [], 0, ""
    for ch in inner:
        if ch == "," and depth == 0:
            items.append(cur)
            cur = ""
            continue
        depth += ch == "{"
        depth -= ch == "}"
        cur += ch
    if cur:
        items.append(cur)
    out = []
    for it in items:
        if it == "self":
            out.append(prefix)
        else:
            out.extend(prefix + "::" + p for p in expand(it))
    return out


def resolve(path, here, files):
    """The file of the longest module prefix of `path` (a `crate::`/`super::`/`self::` path)."""
    parts = path.split("::")
    if parts[0] == "crate":
        base = ()
        parts = parts[1:]
    elif parts[0] in ("super", "self"):
        base = here
        while parts and parts[0] in ("super", "self"):
            if parts[0] == "super":
                base = base[:-1]
            parts = parts[1:]
    else:
        return None
    best = None
    for k in range(len(parts) + 1):
        cand = base + tuple(parts[:k])
        if cand in files:
            best = cand
    return best


def main():
    rules = "--rules" in sys.argv
    crates = [ROOT] + sorted(
        os.path.join(ROOT, "bin", d)
        for d in os.listdir(os.path.join(ROOT, "bin"))
        if os.path.isdir(os.path.join(ROOT, "bin", d))
    )
    bad = 0
    totals = [0, 0, 0]
    for root in crates:
        b, n_files, n_edges, n_circles = check_crate(root, rules)
        bad += b
        totals[0] += n_files
        totals[1] += n_edges
        totals[2] += n_circles
    print(f"check-imports: {len(crates)} crates, {totals[0]} files, {totals[1]} imports, "
          f"{totals[2]} circles" + (", layout rules checked" if rules else ""))
    return 1 if bad else 0


def check_crate(root, rules):
    files = module_files(root)
    graph = {m: set() for m in files if not is_test_file(files[m])}
    texts = {}
    for mod in graph:
        text = strip_test_modules(strip_comments(open(files[mod], encoding="utf-8").read()))
        texts[mod] = text
        # A file's own module path for `super`: for mod.rs/lib.rs it is the folder itself.
        here = mod if os.path.basename(files[mod]) in ("mod.rs", "lib.rs") else mod
        for p in use_paths(text):
            target = resolve(p, here, files)
            if target is None or target == mod or target not in graph:
                continue
            # A parent module (mod.rs) declares its children; importing the parent for an item
            # it defines is an import of that file.
            graph[mod].add(target)
    # Strongly connected components (Tarjan).
    index, low, stack, on, sccs = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                sccs.append(comp)

    sys.setrecursionlimit(10000)
    for v in sorted(graph):
        if v not in index:
            visit(v)
    name = lambda m: os.path.relpath(files[m], os.path.dirname(ROOT))
    bad = 0
    for comp in sccs:
        bad += 1
        print("import circle:", " <-> ".join(sorted(name(m) for m in comp)))
        for m in sorted(comp):
            for t in sorted(graph[m] & set(comp)):
                print(f"    {name(m)} imports {name(t)}")
    if rules:
        for mod, deps in sorted(graph.items()):
            top = mod[0] if mod else ""
            for t in deps:
                ttop = t[0] if t else ""
                if top == "fmu" and ttop in ("fmi2", "fmi3"):
                    print(f"rule: the model layer imports an FMI edition: {name(mod)} -> {name(t)}")
                    bad += 1
                if {top, ttop} == {"fmi2", "fmi3"}:
                    print(f"rule: an edition imports the other: {name(mod)} -> {name(t)}")
                    bad += 1
    n_edges = sum(len(d) for d in graph.values())
    return bad, len(graph), n_edges, len(sccs)


if __name__ == "__main__":
    sys.exit(main())
