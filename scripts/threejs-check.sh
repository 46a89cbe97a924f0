#!/usr/bin/env bash
# Loads .glb files written by `sylva mesh` with three.js's GLTFLoader under Node and checks the
# skinned mesh and its skeleton (tests/turtle/threejs_load.mjs).
#   scripts/threejs-check.sh FILE.glb [--bones N] [--roots R]
# three (npm package, a pinned version) is installed on first use into
# $SYLVA_THREEJS_PREFIX (default: build/tools/threejs in the repository) and reused afterwards.
# Exit status: 0 the file loads and passes the checks, 1 a check failed or three rejected the
# file, 2 bad usage, 77 when three cannot be installed (no node or npm, or no registry): the
# test reports that as a failure.
set -euo pipefail

version=0.170.0
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
prefix=${SYLVA_THREEJS_PREFIX:-$root/build/tools/threejs}

if (($# == 0)); then
    echo "usage: $0 FILE.glb [--bones N] [--roots R]" >&2
    exit 2
fi
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
    echo "threejs-check: node and npm are needed (scripts/setup.sh installs them)" >&2
    exit 77
fi

module="$prefix/node_modules/three"
installed() {
    [[ -f "$module/package.json" ]] &&
        [[ "$(node -p "require('$module/package.json').version")" == "$version" ]]
}
if ! installed; then
    mkdir -p "$prefix"
    # One installer at a time when several tests start together.
    exec 9>"$prefix/.lock"
    flock 9
    if ! installed; then
        echo "threejs-check: installing three@$version into $prefix" >&2
        if ! npm install --prefix "$prefix" --no-audit --no-fund --no-save --silent \
            "three@$version" >&2; then
            echo "threejs-check: cannot install three@$version" >&2
            exit 77
        fi
    fi
    flock -u 9
fi

SYLVA_THREEJS_DIR="$prefix" exec node "$root/tests/turtle/threejs_load.mjs" "$@"
