#!/usr/bin/env python3
"""Keeps files and functions a size a reader can hold (issue 23).

Outside tests/ and generated code: no .h/.cc file over MAX_FILE_LINES lines
and no function body over MAX_FUNCTION_LINES lines (from the line with its
signature's opening brace to its closing brace, lambdas included in their
function). Functions are found on clang-formatted code: a brace block at
namespace or class scope that is not a namespace, class, struct, enum, union or
initializer.

Usage: check_sizes.py [SOURCE_DIR] [--list]   (--list: the longest functions)
"""

import os
import re
import subprocess
import sys

MAX_FILE_LINES = 700
MAX_FUNCTION_LINES = 120
SKIP_PREFIXES = ("tests/",)

TYPE_BLOCK = re.compile(
    r"^\s*(template\s*<.*>\s*)?(namespace|class|struct|union|enum|extern)\b")


def strip(line, in_comment):
    """The line without comments, string and char literals."""
    out, i = [], 0
    while i < len(line):
        if in_comment:
            end = line.find("*/", i)
            if end < 0:
                return "".join(out), True
            i, in_comment = end + 2, False
        elif line.startswith("//", i):
            break
        elif line.startswith("/*", i):
            in_comment = True
            i += 2
        elif line[i] in "\"'":
            quote, i = line[i], i + 1
            while i < len(line) and line[i] != quote:
                i += 2 if line[i] == "\\" else 1
            i += 1
        else:
            out.append(line[i])
            i += 1
    return "".join(out), in_comment


def functions(lines):
    """(name, first line, length) of each function body."""
    found = []
    stack = []  # per open brace: "scope" (namespace/class), "code" or "init"
    statement = ""  # text since the last ; { or } at scope level
    in_comment = False
    for number, raw in enumerate(lines, 1):
        code, in_comment = strip(raw, in_comment)
        if code.lstrip().startswith("#"):
            continue
        for ch in code:
            if ch == "{":
                if stack and stack[-1] in ("code", "init"):
                    stack.append(stack[-1])
                    continue
                head = statement.strip()
                if TYPE_BLOCK.match(head) or not head:
                    stack.append("scope")
                elif head.endswith("=") or "(" not in head:
                    stack.append("init")
                else:
                    stack.append("code")
                    words = head.split("(")[0].split()
                    found.append([words[-1] if words else head, number, 0])
                statement = ""
            elif ch == "}":
                kind = stack.pop() if stack else "scope"
                if kind == "code" and (not stack or stack[-1] == "scope"):
                    found[-1][2] = number - found[-1][1] + 1
                if not stack or stack[-1] == "scope":
                    statement = ""
            elif ch == ";" and (not stack or stack[-1] == "scope"):
                statement = ""
            elif not stack or stack[-1] == "scope":
                statement += ch
        if not stack or stack[-1] == "scope":
            statement += " "
    return [tuple(f) for f in found]


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    root = args[0] if args else os.path.dirname(
        os.path.dirname(os.path.abspath(__file__)))
    listing = "--list" in sys.argv
    paths = subprocess.check_output(
        ["git", "-C", root, "ls-files", "*.h", "*.cc"], text=True).split()
    errors, all_functions = [], []
    for path in paths:
        if path.startswith(SKIP_PREFIXES):
            continue
        with open(os.path.join(root, path), errors="replace") as f:
            lines = f.read().split("\n")
        if len(lines) - 1 > MAX_FILE_LINES:
            errors.append(f"{path}: {len(lines) - 1} lines (at most "
                          f"{MAX_FILE_LINES})")
        for name, start, length in functions(lines):
            all_functions.append((length, f"{path}:{start} {name}"))
            if length > MAX_FUNCTION_LINES:
                errors.append(f"{path}:{start}: {name} is {length} lines (at "
                              f"most {MAX_FUNCTION_LINES})")
    if listing:
        for length, where in sorted(all_functions, reverse=True)[:25]:
            print(f"{length:5d} {where}")
    for e in errors:
        print(e)
    print(f"sizes: {len(errors)} problem(s) in {len(paths)} files")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
