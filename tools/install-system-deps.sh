#!/usr/bin/env bash
# Installs the Debian packages hydrosph needs (HDF5, Open MPI, and what the tests use).
# Idempotent: packages already present are skipped, so `make test` stays fast on a
# machine that has them. Needs root (as on the project's machines and in CI).
set -euo pipefail
pkgs=(cmake g++ libhdf5-dev hdf5-tools libopenmpi-dev openmpi-bin libssl-dev libgtest-dev pkg-config python3-venv)
# Test-only packages: a real single-node Slurm (workflows tests) and Chromium (report check).
if [[ "${1:-}" == "--test" ]]; then
  pkgs+=(slurm-wlm munge chromium)
fi
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]} == 0)); then
  exit 0
fi
if [[ $(id -u) -ne 0 ]]; then
  echo "install-system-deps: missing Debian packages: ${missing[*]}" >&2
  echo "install-system-deps: run as root, or: sudo apt-get install ${missing[*]}" >&2
  exit 1
fi
echo "install-system-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
