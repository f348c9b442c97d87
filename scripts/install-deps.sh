#!/usr/bin/env bash
# Installs the Debian 12 packages injective_param needs to build and test. Idempotent.
set -euo pipefail
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update
$SUDO apt-get install -y --no-install-recommends \
  build-essential cmake \
  libsuitesparse-dev libopenblas0-pthread \
  libeigen3-dev libcgal-dev libgmp-dev libmpfr-dev libboost-dev \
  libopenmesh-dev catch2 python3
