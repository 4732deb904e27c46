#!/usr/bin/env bash
# Installs chute's Debian dependencies; idempotent: apt-get runs only when a package is missing.
set -euo pipefail
pkgs=(build-essential cmake pkg-config libeigen3-dev libsundials-dev libgsl-dev libhdf5-dev catch2
      libtomlplusplus-dev libcli11-dev libopenmpi-dev openmpi-bin
      lammps  # the LAMMPS bridge test (29 Sep 2021 - Update 2 in Debian 12)
      python3-h5py python3-numpy python3-matplotlib python3-nbconvert python3-ipykernel
      paraview python3-paraview) # pvbatch, for the test `paraview: xdmf readers` (~2.5 min)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  SUDO=""; [[ $(id -u) -ne 0 ]] && SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
