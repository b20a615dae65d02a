#!/usr/bin/env bash
# Installs what building disc needs on a Debian machine (idempotent; needs root or sudo).
set -euo pipefail
pkgs="cmake ninja-build g++ libeigen3-dev catch2 libbenchmark-dev libstb-dev"
missing=""
for p in $pkgs; do dpkg -s "$p" >/dev/null 2>&1 || missing="$missing $p"; done
if [ -n "$missing" ]; then
  sudo_cmd=""
  [ "$(id -u)" -eq 0 ] || sudo_cmd="sudo"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq $missing
fi
