#!/usr/bin/env bash
# Every binary's --help exits 0 (abseil 20220623's own exits 1, which a script
# reads as a failure) and lists that binary's own flags; --version exits 0 and
# names the project's version; an unknown flag still fails.
#   tools_help_test.sh NAME=BINARY:FLAG [NAME=BINARY:FLAG ...]
# FLAG is one flag the binary defines, which its --help must list.
set -uo pipefail
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
for spec in "$@"; do
  name="${spec%%=*}" rest="${spec#*=}"
  binary="${rest%:*}" flag="${rest##*:}"
  out="$("$binary" --help 2>&1)"; code=$?
  [ "$code" -eq 0 ] || fail "$name --help exited $code"
  grep -q -- "-$flag" <<<"$out" || fail "$name --help does not list --$flag"
  version="$("$binary" --version 2>&1)"; code=$?
  [ "$code" -eq 0 ] || fail "$name --version exited $code"
  grep -qE '^StyleMotion [0-9]+\.[0-9]+\.[0-9]+$' <<<"$version" ||
    fail "$name --version printed '$version'"
  "$binary" --no_such_flag_anywhere >/dev/null 2>&1 && fail "$name accepted an unknown flag"
done
[ "$failures" -eq 0 ] && echo "all $# binaries: --help and --version exit 0"
exit $((failures > 0))
