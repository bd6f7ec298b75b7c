#!/usr/bin/env python3
"""scripts/check_sizes.py on a small tree: it passes short files and
functions, and names a function over 120 lines and a file over 700."""

import functools
import sys

import checker_test_util


def function(name, body_lines):
    body = "".join(f"  x += {i};  // {{ not a brace\n" for i in range(body_lines))
    return f"int {name}(int x) {{\n{body}  return x;\n}}\n"


def main():
    expect = functools.partial(checker_test_util.expect, "check_sizes.py")
    table = "const int kTable[] = {\n" + "1,\n" * 300 + "};\n"
    results = [
        expect("short code passes", {"a/a.cc": function("Short", 100) + table},
               0, "0 problem(s)"),
        expect("a long function fails", {"a/a.cc": function("Long", 130)}, 1,
               "a/a.cc:1: Long is 133 lines"),
        expect("a long method in a class fails",
               {"a/a.h": "class C {\n public:\n" +
                function("Method", 125).replace("\n", "\n  ") + "};\n"},
               1, "Method is 128 lines"),
        expect("a long file fails",
               {"a/b.cc": "".join(function(f"F{i}", 10) for i in range(60))},
               1, "a/b.cc: 780 lines"),
        expect("tests are not checked",
               {"tests/t.cc": function("Long", 200)}, 0, "0 problem(s)"),
    ]
    return 0 if all(results) else 1


if __name__ == "__main__":
    sys.exit(main())
