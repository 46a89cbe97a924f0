#!/usr/bin/env bash
# Validates glTF files with the Khronos glTF validator and fails on any error or warning.
#   scripts/gltf-validate.sh FILE.glb|FILE.gltf...
# The validator (npm package gltf-validator, a pinned version) is installed on first use
# into $SYLVA_GLTF_VALIDATOR_PREFIX (default: build/tools/gltf-validator in the repository)
# and reused afterwards. Exit status: 0 valid, 1 errors or warnings, 77 when the validator
# cannot be installed (no node or npm, or no registry): the test reports that as a failure.
set -euo pipefail

version=2.0.0-dev.3.10
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
prefix=${SYLVA_GLTF_VALIDATOR_PREFIX:-$root/build/tools/gltf-validator}

if (($# == 0)); then
    echo "usage: $0 FILE.glb|FILE.gltf..." >&2
    exit 2
fi
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
    echo "gltf-validate: node and npm are needed (scripts/setup.sh installs them)" >&2
    exit 77
fi

module="$prefix/node_modules/gltf-validator"
if [[ ! -f "$module/package.json" ]] ||
    [[ "$(node -p "require('$module/package.json').version")" != "$version" ]]; then
    mkdir -p "$prefix"
    # One installer at a time when several tests start together.
    exec 9>"$prefix/.lock"
    flock 9
    if [[ ! -f "$module/package.json" ]] ||
        [[ "$(node -p "require('$module/package.json').version")" != "$version" ]]; then
        echo "gltf-validate: installing gltf-validator@$version into $prefix" >&2
        if ! npm install --prefix "$prefix" --no-audit --no-fund --no-save --silent \
            "gltf-validator@$version" >&2; then
            echo "gltf-validate: cannot install gltf-validator@$version" >&2
            exit 77
        fi
    fi
    flock -u 9
fi

SYLVA_GLTF_VALIDATOR_DIR="$prefix" exec node "$root/tests/turtle/validate_gltf.mjs" "$@"
