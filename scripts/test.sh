#!/usr/bin/env bash
# Installs what is missing, builds Sylva and runs every test with CTest.
# Fails when a test fails, and also when no test ran at all.
#   scripts/test.sh [build-dir]      default: build/ in the repository root
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(dirname "$here")
build_dir=$(realpath -m "${1:-"$root/build"}")
cd "$root"

"$here/build.sh" "$build_dir"

junit="$build_dir/ctest-results.xml"
rm -f "$junit"
echo "test: ctest --test-dir ${build_dir#"$root"/} --output-on-failure -j2"
# --no-tests=error: an empty test list is a failure, not a pass.
ctest --test-dir "$build_dir" --output-on-failure -j2 --no-tests=error --timeout 600 \
    --output-junit "$junit"

# Every test skipped also means nothing was checked.
ran=$(grep -c 'status="run"' "$junit" || true)
if ((ran == 0)); then
    echo "test: no test ran (all skipped or disabled)" >&2
    exit 1
fi
