#!/usr/bin/env python3
"""Checks that no module of a crate imports a module that imports it back.

    python3 scripts/module-cycles.py [CRATE_SRC_DIR ...]   (default: every crate's src/)

Each crate root (`lib.rs`, `main.rs`, `bin/*.rs`) is checked on its own, over
the module files it declares (`mod x;`, followed recursively). A module is a
source file (`foo.rs` or `foo/mod.rs`; inline `mod x { }` blocks belong to
their file, and `#[cfg(test)]` items are left out: tests are not part of the
data flow). Module A *uses* module B when A's code names a path
into B: `crate::b::...`, `super::...`, `self::...`, a child declared with
`mod b;` and then named as `b::...`, or a re-export `pub use b::...`. A path
is resolved to the longest prefix that is a module file; an item re-exported
by a parent (`crate::Animation`) therefore resolves to the parent, and the
parent is followed through its re-exports (`pub use child::Item`) to the
module that defines the item; the re-export itself is no edge (a facade). A
`mod.rs` that both calls its children and defines what they import is a
cycle: shared items belong in a sibling file.

Prints each crate's module and edge counts and every strongly connected
component of more than one module (a cycle), and exits 1 if there is any.
"""
import os
import re
import sys

ROOTS = ["decoder/src", "encoder/src", "ffi/src", "cli/src", "bench/src", "web/src"]


def crate_roots(src):
    """The crate root files in a src directory: lib.rs, main.rs, bin/*.rs."""
    roots = [os.path.join(src, f) for f in ("lib.rs", "main.rs")]
    bin_dir = os.path.join(src, "bin")
    if os.path.isdir(bin_dir):
        roots += sorted(os.path.join(bin_dir, f) for f in os.listdir(bin_dir) if f.endswith(".rs"))
    return [r for r in roots if os.path.isfile(r)]


def module_files(root):
    """{module path tuple: file} for the modules a crate root declares with
    `mod name;`, followed recursively (test-only modules are left out)."""
    mods = {(): root}
    todo = [((), root)]
    while todo:
        path, f = todo.pop()
        code = strip(open(f, encoding="utf-8").read())
        name = os.path.basename(f)
        is_dir_owner = path == () or name == "mod.rs"
        base = os.path.dirname(f) if is_dir_owner else f[:-3]
        for child in re.findall(r"\bmod\s+([a-z_][a-z0-9_]*)\s*;", code):
            for cand in (os.path.join(base, child + ".rs"), os.path.join(base, child, "mod.rs")):
                if os.path.isfile(cand):
                    mods[path + (child,)] = cand
                    todo.append((path + (child,), cand))
                    break
    return mods


def blank_literals(text):
    """Removes comments and the contents of string and char literals."""
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            i = n if j < 0 else j
        elif text.startswith("/*", i):
            depth, i = 1, i + 2
            while i < n and depth:
                if text.startswith("/*", i):
                    depth, i = depth + 1, i + 2
                elif text.startswith("*/", i):
                    depth, i = depth - 1, i + 2
                else:
                    i += 1
        elif c == "r" and re.match(r'r#*"', text[i:]) and not re.match(r"[A-Za-z0-9_]", text[i - 1 : i] or " "):
            hashes = re.match(r"r(#*)\"", text[i:]).group(1)
            end = text.find('"' + hashes, i + 2 + len(hashes))
            out.append('""')
            i = n if end < 0 else end + 1 + len(hashes)
        elif c == '"':
            j = i + 1
            while j < n and text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            out.append('""')
            i = j + 1
        elif c == "'":
            m = re.match(r"'(?:\\.[^']*|[^'\\])'", text[i:])
            if m:
                out.append("' '")
                i += m.end()
            else:  # a lifetime
                out.append(c)
                i += 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


def strip(text):
    """The file's code without comments, literals, and #[cfg(test)] items."""
    text = blank_literals(text)
    out, i = [], 0
    for m in re.finditer(r"#\[cfg\(test\)\]", text):
        if m.start() < i:
            continue
        out.append(text[i : m.start()])
        # Skip the item: up to the end of its first balanced brace block, or a `;`.
        j = m.end()
        depth = 0
        while j < len(text):
            c = text[j]
            if c == "{":
                depth += 1
            elif c == "}":
                depth -= 1
                if depth == 0:
                    j += 1
                    break
            elif c == ";" and depth == 0:
                j += 1
                break
            j += 1
        i = j
    out.append(text[i:])
    return "".join(out)


def expand_use(tree):
    """Expands a use tree `a::{b, c::{d, e}}` into paths; `x as y` is kept
    as `x@y` (so that a name ending in "as..." is not taken for an alias)."""
    tree = re.sub(r"\s+as\s+", "@", tree)
    tree = re.sub(r"\s+", "", tree)
    m = re.match(r"^(.*?)\{(.*)\}$", tree)
    if not m:
        return [tree]
    prefix, inner = m.group(1), m.group(2)
    parts, depth, cur = [], 0, ""
    for c in inner:
        if c == "," and depth == 0:
            parts.append(cur)
            cur = ""
            continue
        depth += c == "{"
        depth -= c == "}"
        cur += c
    if cur:
        parts.append(cur)
    return [p for part in parts if part for p in expand_use(prefix + part)]


def resolve(path, here, mods, children):
    """The module a path names, from module `here`, or None."""
    segs = [s for s in re.split(r"::", path) if s]
    if not segs:
        return None
    base = None
    if segs[0] == "crate":
        base, segs = (), segs[1:]
    elif segs[0] in ("self", "super"):
        base = here
        while segs and segs[0] in ("self", "super"):
            if segs[0] == "super":
                base = base[:-1]
            segs = segs[1:]
    elif segs[0] in children:
        base = here
    else:
        return None
    best = base
    for n in range(1, len(segs) + 1):
        cand = base + tuple(segs[:n])
        if cand in mods:
            best = cand
        else:
            break
    return best


def reexports(mods, codes):
    """{(module, item): path} for every `pub use path::item` (renames too)."""
    out = {}
    for m, code in codes.items():
        children = set(re.findall(r"\bmod\s+([a-z_][a-z0-9_]*)\s*;", code))
        for tree in re.findall(r"\bpub(?:\([a-z]+\))?\s+use\s+([^;]+);", code):
            for p in expand_use(tree):
                alias = re.match(r"^(.*)@([A-Za-z_][A-Za-z0-9_]*)$", p)
                item = alias.group(2) if alias else p.split("::")[-1]
                path = alias.group(1) if alias else p
                out[(m, item)] = (path, children)
    return out


def follow(path, here, mods, children, reexp, depth=0):
    """Resolves a path, following re-exports to the defining module."""
    target = resolve(path, here, mods, children)
    if target is None or depth > 8:
        return target
    segs = [s for s in path.split("::") if s]
    # The segment after the module part: an item the module may re-export.
    consumed = 0
    base = here
    for s in segs:
        if s == "crate":
            base, consumed = (), consumed + 1
        elif s in ("self", "super"):
            base = base[:-1] if s == "super" else base
            consumed += 1
        else:
            break
    rest = segs[consumed + len(target) - len(base):] if len(target) >= len(base) else []
    if rest and (target, rest[0]) in reexp:
        rpath, rchildren = reexp[(target, rest[0])]
        return follow(rpath, target, mods, rchildren, reexp, depth + 1)
    return target


def edges_of(mods):
    edges = {m: set() for m in mods}
    codes = {m: strip(open(f, encoding="utf-8").read()) for m, f in mods.items()}
    reexp = reexports(mods, codes)
    for m, code in codes.items():
        children = set(re.findall(r"\bmod\s+([a-z_][a-z0-9_]*)\s*;", code))
        paths = []
        for tree in re.findall(r"(?<!pub )(?<!\) )\buse\s+([^;]+);", code):
            paths += [re.sub(r"@[A-Za-z_][A-Za-z0-9_]*$", "", p) for p in expand_use(tree)]
        body = re.sub(r"\buse\s+[^;]+;", "", code)
        body = re.sub(r"\bpub(?:\([a-z]+\))?\s+", "", body)
        paths += re.findall(r"\b(?:crate|super|self)(?:::[A-Za-z_][A-Za-z0-9_]*)+", body)
        for c in children:
            paths += re.findall(r"\b%s(?:::[A-Za-z_][A-Za-z0-9_]*)+" % c, body)
        for p in paths:
            target = follow(p, m, mods, children, reexp)
            if target is not None and target != m:
                edges[m].add(target)
    return edges


def cycles(edges):
    """Strongly connected components of more than one node (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in edges[v]:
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
                out.append(comp)

    sys.setrecursionlimit(10000)
    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


def name(m):
    return "crate" if not m else "::".join(m)


def self_test():
    """Checks the checker on two tiny crates: one with a cycle through a
    re-export and a child calling its parent, one without."""
    import tempfile

    def crate(files):
        d = tempfile.mkdtemp()
        for rel, text in files.items():
            os.makedirs(os.path.dirname(os.path.join(d, rel)), exist_ok=True)
            open(os.path.join(d, rel), "w").write(text)
        return cycles(edges_of(module_files(os.path.join(d, "lib.rs"))))

    bad = crate({
        "lib.rs": "mod a;\nmod b;\npub use a::Thing;\n",
        "a.rs": "pub struct Thing;\nfn f() { crate::b::g(); }\n",  # a -> b -> c -> a
        "b/mod.rs": "mod c;\npub fn g() { c::h(); }\npub struct Shared;\n",
        "b/c.rs": "use super::Shared;\nuse crate::Thing; // the re-export leads to a\n"
                  "pub fn h() { let s = \"crate::a::x\"; }\n#[cfg(test)]\nmod tests { use crate::b::*; }\n",
    })
    assert sorted(map(sorted, bad)) == [[("a",), ("b",), ("b", "c")]], bad
    good = crate({
        "lib.rs": "mod a;\nmod b;\npub use a::Thing;\n",
        "a.rs": "pub struct Thing;\n",
        "b/mod.rs": "mod c;\nmod shared;\npub use shared::Shared;\npub fn g() { c::h(); }\n",
        "b/shared.rs": "pub struct Shared;\n",
        "b/c.rs": "use super::shared::Shared;\nuse crate::Thing;\nfn h() { let c = '\"'; }\n",
    })
    assert good == [], good
    # Regression: a module whose name ends in "as..." (`gltf_asset`) was
    # read as an alias (`gltf_` as `set`), resolved to the crate root, and
    # reported as a cycle.
    named = crate({
        "lib.rs": "mod gltf_asset;\nmod b;\npub fn f() { b::g(); }\n",
        "b.rs": "use crate::gltf_asset;\nuse crate::gltf_asset::h as renamed;\n"
                "pub fn g() { gltf_asset::h(); renamed(); }\n",
        "gltf_asset.rs": "pub fn h() {}\n",
    })
    assert named == [], named
    print("module-cycles self-test: ok")


def main():
    if sys.argv[1:] == ["--self-test"]:
        self_test()
        return
    here = os.path.dirname(os.path.abspath(__file__))
    repo = os.path.dirname(here)
    roots = sys.argv[1:] or [os.path.join(repo, r) for r in ROOTS]
    bad = 0
    for src in roots:
        if not os.path.isdir(src):
            continue
        for root in crate_roots(src):
            mods = module_files(root)
            edges = edges_of(mods)
            found = cycles(edges)
            n_edges = sum(len(e) for e in edges.values())
            rel = os.path.relpath(root, repo)
            print(f"{rel}: {len(mods)} modules, {n_edges} imports, {len(found)} cycles")
            for comp in found:
                bad += 1
                members = sorted(comp)
                print("  cycle: " + ", ".join(name(m) for m in members))
                for a in members:
                    for b in sorted(edges[a]):
                        if b in comp:
                            print(f"    {name(a)} -> {name(b)}")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
