#!/usr/bin/env bash
# Installs the dependencies, builds and runs the whole test suite: the README's test command and CI's.
#   tools/check.sh              formatting check, Release build in build/, all tests
#   tools/check.sh --sanitize   AddressSanitizer + UndefinedBehaviorSanitizer build in build-asan/, all tests
#                               except those labelled "slow" (see .ci/run)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
jobs=${VHGRASP_JOBS:-$(nproc)}
# ccache keys relative to the checkout (and not the build folder's path in debug info), so that a fresh clone
# elsewhere on the machine, as CI makes, reuses what an earlier build compiled.
export CCACHE_BASEDIR="$root" CCACHE_NOHASHDIR=1
"$root/tools/install_deps.sh"

if [[ "${1:-}" == "--sanitize" ]]; then
  build=build-asan
  # -O1 -g1 (line tables: stack traces keep functions, files and lines) rather than RelWithDebInfo's -O2 -g:
  # the sanitized compile of a PCL-heavy file takes 78 s instead of 203 s here (src/perception/segmenter.cpp,
  # 2026-12-17), and the sanitized build was most of CI's 75 minutes.
  cmake -S . -B "$build" -DVHGRASP_SANITIZE=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DVHGRASP_BUILD_BENCHMARKS=OFF >/dev/null
  cmake --build "$build" -j "$jobs"
  export ASAN_OPTIONS=detect_leaks=1:abort_on_error=0:strict_string_checks=1
  export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
  (cd "$build" && ctest -j "$jobs" --output-on-failure --timeout 900 -LE slow)
  exit 0
fi

echo "check: clang-format" >&2
unformatted=$(git ls-files '*.cpp' '*.hpp' | xargs clang-format --dry-run 2>&1 | grep -c 'warning:' || true)
if [[ "$unformatted" != 0 ]]; then
  git ls-files '*.cpp' '*.hpp' | xargs clang-format --dry-run 2>&1 | grep 'warning:' | cut -d: -f1 | sort -u >&2
  echo "check: $unformatted formatting differences; run: git ls-files '*.cpp' '*.hpp' | xargs clang-format -i" >&2
  exit 1
fi
build=build
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DVHGRASP_BUILD_BENCHMARKS=ON >/dev/null
cmake --build "$build" -j "$jobs"
(cd "$build" && ctest -j "$jobs" --output-on-failure --timeout 600)
