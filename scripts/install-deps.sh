#!/bin/sh
# Installs the system packages mjharness builds, runs and tests against (Debian): libmujoco-dev
# (MuJoCo 2.2.2), libclang-dev (for bindgen), fonts-dejavu-core (the text of the plots),
# libxml2-utils (xmllint: the JUnit schema test) and chromium (the HTML report's browser test).
# Does nothing when all are installed. Run as root.
set -eu
PACKAGES="libmujoco-dev libclang-dev fonts-dejavu-core libxml2-utils chromium"
if dpkg -s $PACKAGES >/dev/null 2>&1; then
  exit 0
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends $PACKAGES
