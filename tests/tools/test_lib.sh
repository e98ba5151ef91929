# Shared by the shell tests: a temporary folder removed at exit, a failure count, and expect_code.
#   source "$(dirname "$0")/test_lib.sh"   (defines tmp, failures, fail, expect_code, finish)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
expect_code() {  # expected command...: runs it with stdout in $tmp/out and stderr in $tmp/err
  local want=$1; shift
  "$@" >"$tmp/out" 2>"$tmp/err"
  local got=$?
  [[ $got == "$want" ]] || fail "exit $got (want $want): $* -- $(head -c 400 "$tmp/err")"
}
finish() {  # name: the closing line and the exit status
  if [[ $failures == 0 ]]; then echo "$1: all checks passed"; exit 0; fi
  echo "$1: $failures check(s) failed"
  exit 1
}
