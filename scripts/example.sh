#!/usr/bin/env bash
# Quick start: installs what is missing, builds Sylva in build/ and expands one example grammar.
set -euo pipefail

EXAMPLE=examples/abop/fig1_24a.lsys  # relative to the repository root
STEPS=5

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(dirname "$here")
cd "$root"

"$here/build.sh" "$root/build"

if [[ ! -f "$EXAMPLE" ]]; then
    echo "example: $EXAMPLE not found" >&2
    exit 1
fi
echo "example: sylva expand $EXAMPLE -n $STEPS --stats"
exec "$root/build/studio/sylva" expand "$EXAMPLE" -n "$STEPS" --stats
