#!/usr/bin/env bash
# Set up, build and run the whole test suite (ctest). .ci/run calls exactly this.
# Usage: bash pipeline/test.sh
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
galaxyvdb_install
galaxyvdb_build -DGALAXYVDB_BUILD_TESTS=ON
ctest --test-dir "$GALAXYVDB_BUILD" -j "$(nproc)" --output-on-failure
