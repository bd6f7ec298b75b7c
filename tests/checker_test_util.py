"""Runs one of scripts/' tree checkers on a small tree made for a test, and
reports each expectation as a line ("ok   name" or "FAIL name: output")."""

import os
import subprocess
import sys
import tempfile

SCRIPTS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..",
                       "scripts")


def run_checker(script, files):
    """(exit code, stdout) of scripts/<script> on a git tree of `files`."""
    with tempfile.TemporaryDirectory() as root:
        for path, text in files.items():
            full = os.path.join(root, path)
            os.makedirs(os.path.dirname(full), exist_ok=True)
            with open(full, "w") as f:
                f.write(text)
        subprocess.check_call(["git", "init", "-q", root])
        subprocess.check_call(["git", "-C", root, "add", "-A"])
        result = subprocess.run(
            [sys.executable, os.path.join(SCRIPTS, script), root],
            capture_output=True, text=True)
        return result.returncode, result.stdout


def expect(script, name, files, want_code, want_text):
    code, out = run_checker(script, files)
    ok = code == want_code and want_text in out
    print(("ok   " if ok else "FAIL ") + name + ("" if ok else ": " + out))
    return ok
