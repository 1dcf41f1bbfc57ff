#!/usr/bin/env bash
# expect_output.sh ok|fail REGEX CMD...: runs CMD and passes only when its exit status is as
# expected (ok: 0, fail: not 0) *and* its output (stdout and stderr) matches the extended REGEX.
# ctest's own PASS_REGULAR_EXPRESSION ignores the exit status, so a command that printed the
# expected line and then failed (psp diff over its tolerance) passed. Exit 77 (skip) passes through.
set -uo pipefail
mode=$1 regex=$2
shift 2
out=$("$@" 2>&1)
rc=$?
printf '%s\n' "$out"
[ "$mode" = ok ] && [ $rc -eq 77 ] && exit 77
if [ "$mode" = ok ] && [ $rc -ne 0 ]; then echo "expect_output: exit status $rc, 0 expected"; exit 1; fi
if [ "$mode" = fail ] && [ $rc -eq 0 ]; then echo "expect_output: exit status 0, a failure expected"; exit 1; fi
if ! printf '%s' "$out" | grep -Ezq -- "$regex"; then
  echo "expect_output: the output does not match: $regex"
  exit 1
fi
