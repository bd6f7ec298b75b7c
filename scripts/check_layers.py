#!/usr/bin/env python3
"""Enforces the source tree's layering, as Chromium's include rules do.

Each folder with a DEPS file lists the project folders its files (and those of
its subfolders without a DEPS of their own) may include besides their own;
`*` allows any. The check fails on:
  - an #include "..." of a project folder the DEPS does not list;
  - an #include of a project header that does not exist;
  - two modules (a .h and its .cc) that include each other;
  - a cycle among the folders the DEPS files allow.
Third-party headers (absl/, grpcpp/, ...) are not the project's and pass.

Usage: check_layers.py [SOURCE_DIR]   (default: this script's repository)
"""

import os
import re
import subprocess
import sys

# First path components of project headers, and generated project headers.
PROJECT_ROOTS = ("common", "models", "server", "client", "tests")
GENERATED = ("stylemotion/v1/",)  # the API's generated headers (proto/)
GENERATED_SUFFIXES = (".pb.h", "common/version.h")
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.M)


def tracked_sources(root):
    out = subprocess.check_output(
        ["git", "-C", root, "ls-files", "*.h", "*.cc"], text=True)
    return [p for p in out.split() if p]


def read_deps(root):
    deps = {}
    for dirpath, _, names in os.walk(root):
        if "DEPS" not in names or "/build" in dirpath or "/." in dirpath:
            continue
        folder = os.path.relpath(dirpath, root)
        with open(os.path.join(dirpath, "DEPS")) as f:
            lines = [l.split("#")[0].strip() for l in f]
        deps[folder] = {l for l in lines if l}
    return deps


def governing(folder, deps):
    while folder not in deps:
        if not folder or folder == ".":
            return None
        folder = os.path.dirname(folder)
    return folder


def project_folder(include):
    """The folder a project include names, or None for third-party ones."""
    if include.startswith(GENERATED):
        return os.path.dirname(include)
    if include.split("/")[0] in PROJECT_ROOTS:
        return os.path.dirname(include)
    return None


def folder_cycles(deps):
    graph = {f: {d for d in allowed if d in deps and d != f}
             for f, allowed in deps.items() if "*" not in allowed}
    errors, state = [], {}

    def visit(node, path):
        state[node] = "open"
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == "open":
                errors.append("DEPS cycle: " + " -> ".join(path + [nxt]))
            elif nxt not in state:
                visit(nxt, path + [nxt])
        state[node] = "done"

    for node in sorted(graph):
        if node not in state:
            visit(node, [node])
    return errors


def check(root):
    deps = read_deps(root)
    sources = tracked_sources(root)
    tracked = set(sources)
    errors = folder_cycles(deps)
    module_edges = {}
    for path in sources:
        folder = os.path.dirname(path)
        rule = governing(folder, deps)
        if rule is None:
            errors.append(f"{path}: no DEPS file governs {folder}/")
            continue
        allowed = deps[rule]
        with open(os.path.join(root, path), errors="replace") as f:
            text = f.read()
        module = os.path.splitext(path)[0]
        for include in INCLUDE.findall(text):
            target = project_folder(include)
            if target is None:
                continue
            generated = include.startswith(GENERATED) or include.endswith(
                GENERATED_SUFFIXES)
            if not generated and include not in tracked:
                errors.append(f"{path}: includes {include}, which does not exist")
                continue
            if target != folder and target != rule and "*" not in allowed and \
                    target not in allowed:
                errors.append(f"{path}: includes {include}; {rule}/DEPS does "
                              f"not allow {target}/")
            other = os.path.splitext(include)[0]
            if other != module:
                module_edges.setdefault(module, set()).add(other)
    for a, targets in sorted(module_edges.items()):
        for b in sorted(targets):
            if a < b and a in module_edges.get(b, ()):
                errors.append(f"{a} and {b} include each other")
    return errors, len(sources)


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(
        os.path.dirname(os.path.abspath(__file__)))
    errors, count = check(root)
    for e in errors:
        print(e)
    if errors:
        print(f"layering: {len(errors)} problem(s) in {count} files")
        return 1
    print(f"layering: {count} files follow the DEPS rules")
    return 0


if __name__ == "__main__":
    sys.exit(main())
