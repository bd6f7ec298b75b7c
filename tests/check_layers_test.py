#!/usr/bin/env python3
"""scripts/check_layers.py on a small tree: it passes a clean one and names
each kind of break (a disallowed arrow, a missing header, two modules that
include each other, a DEPS cycle)."""

import functools
import sys

import checker_test_util


CLEAN = {
    "models/math/DEPS": "",
    "models/math/a.h": "#include <vector>\n",
    "models/model/DEPS": "models/math\n",
    "models/model/m.h": '#include "models/math/a.h"\n#include "absl/status/status.h"\n',
    "models/model/m.cc": '#include "models/model/m.h"\n',
}


def main():
    expect = functools.partial(checker_test_util.expect, "check_layers.py")
    results = [
        expect("clean tree passes", CLEAN, 0, "3 files follow"),
        expect("upward arrow fails", {**CLEAN, "models/math/b.h":
                                      '#include "models/model/m.h"\n'}, 1,
               "models/math/DEPS does not allow models/model/"),
        expect("missing header fails", {**CLEAN, "models/model/n.h":
                                        '#include "models/math/gone.h"\n'}, 1,
               "does not exist"),
        expect("mutual include fails", {**CLEAN,
                                        "models/math/p.h": '#include "models/math/q.h"\n',
                                        "models/math/q.cc": '#include "models/math/p.h"\n',
                                        "models/math/q.h": ""}, 1,
               "include each other"),
        expect("DEPS cycle fails", {**CLEAN, "models/math/DEPS": "models/model\n"},
               1, "DEPS cycle"),
        expect("folder without DEPS fails", {**CLEAN, "server/s.cc": ""}, 1,
               "no DEPS file governs server/"),
    ]
    return 0 if all(results) else 1


if __name__ == "__main__":
    sys.exit(main())
