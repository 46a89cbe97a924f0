#!/usr/bin/env bash
# Quick start: installs what is missing, builds Sylva and expands one example grammar.
#   scripts/example.sh [build-dir]      default: build/ in the repository root
set -euo pipefail

EXAMPLE=examples/abop/fig1_24a.lsys  # relative to the repository root
STEPS=5

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(dirname "$here")
build_dir=$(realpath -m "${1:-"$root/build"}")
cd "$root"

"$here/build.sh" "$build_dir"

if [[ ! -f "$EXAMPLE" ]]; then
    echo "example: $EXAMPLE not found" >&2
    exit 1
fi
echo "example: sylva expand $EXAMPLE -n $STEPS --stats"
exec "$build_dir/studio/sylva" expand "$EXAMPLE" -n "$STEPS" --stats
