#!/usr/bin/env bash
# The default benchmark: installs everything, builds, and runs teapot-stadium with brute force,
# bvh, embree and cgal-aabb over primary, shadow and diffuse rays, verified against brute force
# and Embree. Prints a summary table; results land in results/default/ (results.csv and
# manifest.json). Extra arguments go to `raybench run` (see `raybench run --help`).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
build/release/harness/raybench run --out results/default "$@"
