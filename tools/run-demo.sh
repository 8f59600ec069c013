#!/usr/bin/env bash
# Installs missing Debian packages, builds BulletFEM (Release) in build/ and runs the main demo:
# the paper's parallel-plates scene, planned, simulated and rendered headless.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install-deps.sh --with-video
# Only what the demo runs: femplan and the Python module (no tests, no benchmarks, so none of
# the test-only packages: tools/install-deps.sh --tests is the test command's).
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DBULLETFEM_BUILD_TESTS=OFF -DBULLETFEM_BUILD_BENCHMARKS=OFF
cmake --build build -j"$(nproc)" --target femplan bulletfem
# The bulletfem Python module into the interpreter's site directory for local packages (Debian:
# /usr/local/lib/python3.11/dist-packages, on /usr/bin/python3's sys.path): `python3 -c "import
# bulletfem"` then works in any new shell, no PYTHONPATH (docs/python.md; a venv: see there).
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
$SUDO cmake --install build --component python
./build/demos/femplan run data/scenes/parallel_plates.json --out out/parallel_plates
echo "Images: out/parallel_plates/frames/frame_NNNN.png, out/parallel_plates/plots.png, video out/parallel_plates/video.mp4;"
echo "metrics: out/parallel_plates/metrics.json and series.csv"
