#!/usr/bin/env bash
# Installs, with apt-get, exactly the Debian 12 packages CubePlan needs that are
# missing on this machine. Does nothing when all are present. Non-interactive; run as
# root (or with sudo available). Used by both set-up commands in the README.
set -euo pipefail

packages=(
  g++ cmake ninja-build pkg-config
  libeigen3-dev libfcl-dev libassimp-dev nlohmann-json3-dev libompl-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  qt6-base-dev libqt6opengl6-dev qt6-charts-dev qt6-svg-dev libgl-dev
  xvfb xauth fonts-dejavu-core
  libopencv-dev libmrpt-comms-dev libmrpt-poses-dev libssl-dev zlib1g-dev libyaml-cpp-dev
  clang lld libfuzzer-14-dev libclang-rt-14-dev
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
if [ "$(id -u)" -eq 0 ]; then
  as_root=()
elif command -v sudo >/dev/null 2>&1; then
  as_root=(sudo)
else
  echo "install-deps: missing packages and not root: ${missing[*]}" >&2
  exit 1
fi
export DEBIAN_FRONTEND=noninteractive
"${as_root[@]}" apt-get update -qq
"${as_root[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
