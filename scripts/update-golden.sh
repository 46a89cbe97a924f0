#!/usr/bin/env bash
# Regenerates the golden images in tests/render/golden/ after an intended change in what the
# renderer draws: builds, renders every golden case with the `sylva` program and copies the
# renders over the references. Look at the new PNGs before committing them.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh
mkdir -p tests/render/golden
cd build/tests/render
SYLVA_UPDATE_GOLDEN=1 ./render_golden_tests --gtest_filter='Examples/Golden.*' >/dev/null || true
cd - >/dev/null
git status --short tests/render/golden
echo "update-golden: references written to tests/render/golden/; look at them, then commit"
