#!/bin/sh
# Installs the system packages mjharness builds against (Debian): libmujoco-dev (MuJoCo 2.2.2)
# and libclang-dev (for bindgen). Does nothing when both are already installed. Run as root.
set -eu
if dpkg -s libmujoco-dev libclang-dev >/dev/null 2>&1; then
  exit 0
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq libmujoco-dev libclang-dev
