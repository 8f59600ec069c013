#!/usr/bin/env bash
# Installs the Debian 12 packages BulletFEM needs. Only packages that are missing are installed;
# run as root or with sudo available.
#
#   tools/install-deps.sh [--with-video] [--tests]
#
# By default, what building BulletFEM and running femplan and the Python module need:
#   build:     cmake g++ make pkg-config
#   physics:   libbullet-dev (Bullet 3.24, float precision) libeigen3-dev
#   planner:   libompl-dev and what its CMake config links: libboost-serialization-dev
#              libboost-filesystem-dev libboost-system-dev libode-dev
#   meshes:    libassimp-dev
#   scenes:    nlohmann-json3-dev (scene JSON files)
#   femplan:   libcli11-dev (command-line options)
#   rendering: libegl-dev libopengl-dev libgl-dev libgl1-mesa-dri libegl-mesa0 libpng-dev;
#              libfreetype-dev fonts-dejavu-core (legend and plot text)
#   python:    pybind11-dev python3-dev (the bulletfem module), python3-numpy (its arrays),
#              python3-matplotlib (demos/python plots)
# --with-video: ffmpeg (femplan's video.mp4; the demo command asks for it).
# --tests (the test command asks for it; none of it is needed to build or run BulletFEM):
#   tests:     libgtest-dev libbenchmark-dev python3-pytest (tests/python)
#   sweeps:    parallel (femplan sweep --jobs N runs the jobs with GNU parallel; also for users of
#              sweeps); slurm-wlm munge (the `slurm` test runs the emitted job array on a one-node
#              Slurm on localhost; installing them starts their system services)
set -euo pipefail

PACKAGES=(
  cmake g++ make pkg-config
  libbullet-dev libeigen3-dev
  libompl-dev libboost-serialization-dev libboost-filesystem-dev libboost-system-dev libode-dev
  libassimp-dev
  nlohmann-json3-dev
  libcli11-dev
  libegl-dev libopengl-dev libgl-dev libgl1-mesa-dri libegl-mesa0 libpng-dev
  libfreetype-dev fonts-dejavu-core
  pybind11-dev python3-dev python3-numpy python3-matplotlib
)
for option in "$@"; do
  case "$option" in
    --with-video) PACKAGES+=(ffmpeg) ;;
    --tests) PACKAGES+=(libgtest-dev libbenchmark-dev python3-pytest parallel slurm-wlm munge) ;;
    *) echo "install-deps: unknown option '$option' (expected --with-video, --tests)" >&2; exit 2 ;;
  esac
done

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all Debian packages present"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
