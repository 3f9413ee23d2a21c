#!/usr/bin/env bash
# Installs the system packages the build needs when they are missing:
# Debian's OpenBLAS (build.rs links it for Clarabel's SDP support) and g++
# (libFuzzer's C++ for the fuzz targets, scripts/fuzz.sh).
set -euo pipefail
need=()
for pkg in libopenblas-dev g++; do
  dpkg -s "$pkg" >/dev/null 2>&1 || need+=("$pkg")
done
if [ ${#need[@]} -gt 0 ]; then
  echo "installing ${need[*]} ..." >&2
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need[@]}" >/dev/null
fi
