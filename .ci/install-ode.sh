#!/usr/bin/env bash
# Install Debian's ODE (libode8: ODE 0.16, double precision, about 1 MB) for the third
# physics engine, physics.engine = "ode" (record/ode_binding.py loads libode.so.8 with
# ctypes; no Python package is involved), and a C compiler (gcc, libc6-dev) for climb's
# ODE step (record/ode_step.c, built by `pip install` through setup.py; run this before
# `make install`). Run as root; idempotent.
set -euo pipefail
missing=()
ldconfig -p 2>/dev/null | grep -q 'libode\.so\.8' || missing+=(libode8)
{ command -v gcc >/dev/null && [ -e /usr/include/math.h ]; } || missing+=(gcc libc6-dev)
if [ ${#missing[@]} -eq 0 ]; then
    echo "install-ode: libode.so.8 and gcc already present"
    exit 0
fi
if [ "$(id -u)" -ne 0 ]; then
    echo "install-ode: ${missing[*]} missing and this is not root; run as root:" >&2
    echo "    apt-get update && apt-get install -y ${missing[*]}" >&2
    exit 1
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update
apt-get install -y "${missing[@]}"
ldconfig -p | grep 'libode\.so\.8'
