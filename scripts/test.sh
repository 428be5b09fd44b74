#!/usr/bin/env bash
# Installs everything, builds, and runs every test: the C++ suites under ctest and, once the
# analysis package exists, its pytest suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
ctest --preset release
if [[ -f analysis/pyproject.toml ]]; then
  .venv/bin/python -m pytest -q analysis/tests
fi
