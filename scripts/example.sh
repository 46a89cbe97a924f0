#!/usr/bin/env bash
# Quick start: installs what is missing, builds Sylva, then grows and renders the built-in
# default tree (examples/default_tree.lsys, compiled into the program) as a 1280x720 PNG.
#   scripts/example.sh [build-dir]      default: build/ in the repository root
# The image is written to tree.png in the build directory.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(dirname "$here")
build_dir=$(realpath -m "${1:-"$root/build"}")
cd "$root"

"$here/build.sh" "$build_dir"

image="$build_dir/tree.png"
echo "example: sylva render -o $image"
exec "$build_dir/studio/sylva" render -o "$image"
