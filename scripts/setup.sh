#!/usr/bin/env bash
# Installs what is missing to build demcal on Debian 12 (as root, or through sudo).
set -euo pipefail
packages=(g++ make cmake pkg-config
          libeigen3-dev libgsl-dev libnlopt-cxx-dev libfmt-dev doctest-dev
          libcli11-dev libtomlplusplus-dev nlohmann-json3-dev
          gnuplot-nox chromium
          python3)  # scripts/ only: the SLURM test's and the DEM scripts' comparisons of JSON output
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  echo "setup: installing ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}"
fi
