#!/usr/bin/env bash
# The README's test command: install what is missing, build, run every test (ctest).
# Real data (../shared/data) is used when present; those tests skip with a reason otherwise.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
bash deploy/install-deps.sh  # Everything, the test-only packages (a browser) included.
bash deploy/build.sh
ctest --test-dir build --output-on-failure -j"$(nproc 2>/dev/null || echo 2)" --timeout 600
