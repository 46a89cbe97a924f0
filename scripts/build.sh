#!/usr/bin/env bash
# Installs what is missing (scripts/setup.sh), configures a Release build with CMake (Ninja when
# available) and builds it with all cores.
#   scripts/build.sh [build-dir]      default: build/ in the repository root
# Extra CMake arguments can be passed in SYLVA_CMAKE_ARGS (e.g. "-DSYLVA_BUILD_BENCH=OFF").
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(dirname "$here")
build_dir=${1:-"$root/build"}

"$here/setup.sh"

args=(-S "$root" -B "$build_dir" -DCMAKE_BUILD_TYPE=Release)
# A build dir keeps the generator it was made with; choose one only for a new dir.
if [[ ! -f "$build_dir/CMakeCache.txt" ]] && command -v ninja >/dev/null 2>&1; then
    args+=(-G Ninja)
fi
# shellcheck disable=SC2206  # word splitting of the extra arguments is intended
args+=(${SYLVA_CMAKE_ARGS:-})

echo "build: configuring $build_dir"
cmake --log-level=WARNING "${args[@]}"
echo "build: building with $(nproc) jobs"
cmake --build "$build_dir" -j "$(nproc)"
echo "build: done"
