#!/usr/bin/env bash
# Builds the lsystem and animate tests with clang, AddressSanitizer and
# UndefinedBehaviorSanitizer in build-asan/ and runs them. Any sanitizer report (including a
# leak) fails.
#   scripts/sanitize.sh [build-dir]      default: build-asan/ in the repository root
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(dirname "$here")
build_dir=${1:-"$root/build-asan"}

"$here/setup.sh"

args=(-S "$root" -B "$build_dir"
      -DCMAKE_BUILD_TYPE=RelWithDebInfo
      -DSYLVA_SANITIZE=ON
      -DSYLVA_BUILD_BENCH=OFF
      -DSYLVA_BUILD_STUDIO=OFF)
if [[ ! -f "$build_dir/CMakeCache.txt" ]] && command -v ninja >/dev/null 2>&1; then
    args+=(-G Ninja)
fi

echo "sanitize: configuring $build_dir (clang, ASan + UBSan)"
CC=clang CXX=clang++ cmake --log-level=WARNING "${args[@]}"
suites=(lsystem_tests animate_tests)
echo "sanitize: building ${suites[*]}"
cmake --build "$build_dir" -j "$(nproc)" --target "${suites[@]}"

status=0
for suite in "${suites[@]}"; do
    tests=$(find "$build_dir" -type f -name "$suite" -perm -u+x | head -n 1)
    if [[ -z "$tests" ]]; then
        echo "sanitize: $suite was not built" >&2
        exit 1
    fi
    log="$build_dir/sanitize-$suite.log"
    echo "sanitize: running $tests (log: $log)"
    set +e
    (
        cd "$root"
        ASAN_OPTIONS=detect_leaks=1:halt_on_error=1 \
        UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
            "$tests" --gtest_brief=1
    ) 2>&1 | tee "$log"
    suite_status=${PIPESTATUS[0]}
    set -e
    # A report that somehow did not change the exit code still fails the run.
    if grep -Eq 'ERROR: (Address|Leak|UndefinedBehavior)Sanitizer|[0-9]+:[0-9]+: runtime error:' \
            "$log"; then
        echo "sanitize: sanitizer report found in $log" >&2
        ((suite_status != 0)) || suite_status=1
    fi
    if ((suite_status != 0)); then
        echo "sanitize: $suite FAILED (exit $suite_status)" >&2
        status=$suite_status
    fi
done
if ((status != 0)); then
    exit "$status"
fi
echo "sanitize: passed"
