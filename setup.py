"""climb's two compiled parts, built by setuptools with the system's C compiler (everything
else is in pyproject.toml); both optional: without a C compiler the install goes on (pip
prints the compiler's error).

- record/ode_step.c: the ODE world's per-step work (record/ode_world.py), a plain shared
  library loaded with ctypes (record/ode_binding.py, `load_step`). It includes neither
  Python.h nor ODE's headers and links only libm: ODE's functions are handed over at run
  time, so it builds on a machine without libode8 or libode-dev. Without it only
  physics.engine = "ode" stops, with one line saying what to install.
- record/msgjson.c (+ record/shortest.cpp): a control step's messages as JSON bytes (record/messages_out.py,
  `encode_step`), a CPython extension; without it the same bytes come from Python (slower)."""

from setuptools import Extension, setup

setup(ext_modules=[Extension(
    "climb.record._ode_step", ["record/ode_step.c"],
    # -ffp-contract=off: no fused multiply-add the source does not write (it reproduces
    # numpy's results bit for bit); -O2 after Python's own flags.
    extra_compile_args=["-std=c99", "-O2", "-ffp-contract=off", "-fno-fast-math"],
    libraries=["m"],
    optional=True,
), Extension(
    "climb.record._msgjson", ["record/msgjson.c", "record/shortest.cpp"],
    # the same float arithmetic as record/messages_out.py: no contraction into fused
    # multiply-adds, no fast-math; shortest.cpp needs C++17's std::to_chars (GCC >= 11)
    extra_compile_args=["-O2", "-ffp-contract=off", "-fno-fast-math"],
    libraries=["m", "stdc++"],
    optional=True,
)])
