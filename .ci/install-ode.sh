#!/usr/bin/env bash
# Install Debian's ODE (libode8: ODE 0.16, double precision, about 1 MB) for the third
# physics engine, physics.engine = "ode" (record/ode_binding.py loads libode.so.8 with
# ctypes; no Python package is involved). Run as root; idempotent.
set -euo pipefail
if ldconfig -p 2>/dev/null | grep -q 'libode\.so\.8'; then
    echo "install-ode: libode.so.8 already present"
    exit 0
fi
if [ "$(id -u)" -ne 0 ]; then
    echo "install-ode: libode.so.8 is missing and this is not root; run as root:" >&2
    echo "    apt-get update && apt-get install -y libode8" >&2
    exit 1
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update
apt-get install -y libode8
ldconfig -p | grep 'libode\.so\.8'
