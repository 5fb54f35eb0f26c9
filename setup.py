"""The one compiled part of climb: record/ode_step.c, the ODE world's per-step work
(record/ode_world.py), built by setuptools with the system's C compiler as a plain shared
library and loaded with ctypes (record/ode_binding.py, `load_step`). It includes neither
Python.h nor ODE's headers and links only libm: ODE's functions are handed over at run
time, so it builds on a machine without libode8 or libode-dev. Optional: without a C
compiler the install goes on (pip prints the compiler's error) and only physics.engine =
"ode" stops, with one line saying what to install. Everything else is in pyproject.toml."""

from setuptools import Extension, setup

setup(ext_modules=[Extension(
    "climb.record._ode_step", ["record/ode_step.c"],
    # -ffp-contract=off: no fused multiply-add the source does not write (it reproduces
    # numpy's results bit for bit); -O2 after Python's own flags.
    extra_compile_args=["-std=c99", "-O2", "-ffp-contract=off", "-fno-fast-math"],
    libraries=["m"],
    optional=True,
)])
