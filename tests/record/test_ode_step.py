"""climb's compiled ODE step (record/ode_step.c, built by setup.py, loaded by
record/ode_binding.py): it builds without ODE and loads lazily, an ODE world steps only
through it (no Python fallback), and it gives the results of the Python/numpy step it
replaced (16d7abf) to the bit: a golden recorded at 16d7abf, and 16d7abf's numpy code as
the oracle of every ODE step's belt motion and every physics step's contacts."""

from __future__ import annotations

import ctypes
import hashlib
import shutil
import subprocess
import sys
from collections import Counter

import numpy as np
import pytest

from climb.config import TrialConfig
from climb.errors import RecordError
from climb.record import ode_binding
from climb.trialfile import read_trial

ODE = {"physics.engine": "ode"}
needs_ode = pytest.mark.skipif(not ode_binding.available(), reason=ode_binding.MISSING)

#: A 3 s ODE trial in which the robot rides the sphere (its sprockets touch ground and
#: sphere from t = 1.2 s: the steps whose belt motion 16d7abf computed with numpy).
TRIAL = {**ODE, "control.strategy": "baseline", "start.y0_m": 0.0, "seed": 0, "duration_s": 3.0}
TOPICS = ("/tf", "/contacts", "/contacts/window", "/robot/state", "/sphere/state")
#: `digest` of TRIAL recorded at commit 16d7abf (the Python/numpy ODE step) on the
#: development machine (Debian's libode8 0.16.2, numpy 2.4, x86-64).
GOLDEN_16D7ABF = "b19c048f6578c626af615b7dda46cbcf738bc7b95e62f3c3fdbef58a0f86faf4"
needs_debian_ode = pytest.mark.skipif(ode_binding.available() and ode_binding.version() != "0.16.2",
                                      reason="the golden was recorded with Debian's libode8 0.16.2")


def digest(path) -> str:
    """sha256 of TOPICS' log times and payloads."""
    rec = read_trial(path)
    h = hashlib.sha256()
    for topic in TOPICS:
        t = rec.topic(topic)
        h.update(topic.encode())
        for ns, data in zip(t.log_time_ns, t.data):
            h.update(int(ns).to_bytes(8, "little"))
            h.update(data)
    return h.hexdigest()


# ------------------------------------------------------------------------ build and loading
def test_the_step_is_built_without_ode_and_loads_without_libode8():
    """setup.py's extension is a plain shared library that does not link libode (ODE's
    functions are handed over at run time); importing the ODE world loads neither it nor
    libode, and it loads where libode8 is missing."""
    path = ode_binding.step_path()
    assert path is not None, ode_binding.STEP_MISSING
    if shutil.which("readelf"):
        needed = subprocess.run(["readelf", "-d", path], capture_output=True, text=True, check=True).stdout
        assert "NEEDED" in needed and "libode" not in needed
    code = ("from climb.record import ode_binding as b\n"
            "import climb.record.ode_world, climb.record.engines\n"
            "lazy = (b._lib, b._step_lib, open('/proc/self/maps').read().count('_ode_step'))\n"
            "b.LIBRARY = 'libode-not-installed.so.99'\n"
            "b.load_step()\n"
            "maps = open('/proc/self/maps').read()\n"
            "print(lazy, b.available(), 'libode' in maps, '_ode_step' in maps)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["(None,", "None,", "0)", "False", "False", "True"]


@needs_ode
def test_without_the_compiled_step_ode_stops_with_one_line(monkeypatch, tmp_path, capsys):
    """No silent fallback: an ODE world without record/ode_step.c is a one-line error."""
    from climb.cli import main
    from climb.record.ode_world import OdeWorld

    monkeypatch.setattr(ode_binding, "_step_lib", None)
    monkeypatch.setattr(ode_binding, "STEP_MODULE", "climb.record._no_such_ode_step")
    with pytest.raises(RecordError, match=r"ode_step\.c.*make install"):
        OdeWorld(TrialConfig().with_overrides(ODE))
    assert main(["record", "--set", "physics.engine=ode", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    errors = [line for line in err.splitlines() if "error" in line]
    assert len(errors) == 1 and "make install" in errors[0] and "Traceback" not in err


@needs_ode
def test_an_ode_world_steps_in_the_compiled_step_alone():
    """`OdeWorld.step` calls no ODE function from Python: the binding can be taken away and
    the robot still settles on its lugs, with the contacts the readers report."""
    from climb.record.ode_world import OdeWorld

    with OdeWorld(TrialConfig().with_overrides(ODE)) as w:
        assert w._steps is ode_binding.load_step().climb_ode_steps
        w.place_obstacle(0, 50.0, 50.0, 0.0)
        w.place_robot(0.0, 0.0, 0.0, 0.0)
        lib, w._ode = w._ode, None
        for _ in range(120):
            w.step()
        w._ode = lib
        ground = w.ground_contacts()
        assert w._st.n_contacts >= 40 and len(ground) >= 40
        assert sum(c.normal_force_n for c in ground) == pytest.approx(19.53 * 9.81, rel=0.02)
        assert w.ground_points() == [(c.position_on_b, c.normal_force_n) for c in ground]


@needs_ode
def test_a_fresh_world_repeats_its_trajectory():
    """Two worlds, one after the other, from the same start and commands: the same bits
    (the belts' and lugs' state is the world's, ODE's generator is reseeded per world)."""
    from climb.record.ode_world import OdeWorld

    def run():
        with OdeWorld(TrialConfig().with_overrides(ODE)) as w:
            w.place_obstacle(0, 0.35, 0.0, 0.0)
            w.place_robot(0.0, 0.0, 0.0, 0.0)
            w.set_tracks(3.0, 2.0)
            out = []
            for _ in range(240):
                w.step()
                out.append((w.robot_com(), w.obstacle_pose(0), tuple(w._st.belt), w.contacts()))
            return repr(out)

    assert run() == run()


def test_the_start_up_check_catches_a_blas_that_is_not_the_shims_arithmetic():
    """The shim's matrix products are numpy's here (x86-64 OpenBLAS), and the check that
    decides so rejects the same products computed without fused multiply-adds (what
    another BLAS kernel could do): those steps would then go to numpy."""
    from climb.record.ode_world import CHECK_ROWS, rows_matching_numpy

    lib = ode_binding.load_step()
    if rows_matching_numpy(lib.climb_ode_mm, "mm") < CHECK_ROWS:
        pytest.skip("numpy's BLAS here is not the one record/ode_step.c reproduces")
    assert rows_matching_numpy(lib.climb_ode_mv, "mv") == CHECK_ROWS

    def plain(which):
        def fn(a_p, r_p, out_p, m):
            a = np.ctypeslib.as_array((ctypes.c_double * (3 * m)).from_address(a_p)).reshape(m, 3)
            r = np.ctypeslib.as_array((ctypes.c_double * 12).from_address(r_p)).reshape(3, 4)[:, :3]
            out = np.ctypeslib.as_array((ctypes.c_double * (3 * m if which == "mm" else m)).from_address(out_p))
            rows = (r if which == "mm" else r[:, :1].T)
            prod = [(x[0] * y[0] + x[1] * y[1]) + x[2] * y[2] for x in a.tolist() for y in rows.tolist()]
            out[:] = prod
        return fn

    assert rows_matching_numpy(plain("mm"), "mm") < 2
    assert rows_matching_numpy(plain("mv"), "mv") < 2


# ------------------------------------------------------------------------ 16d7abf's results
def _check_numpy_rows():
    from climb.record import ode_world

    lib = ode_binding.load_step()
    mm, mv = ode_world._numpy_rows_ok(lib)
    if mm < 16:
        pytest.skip(f"numpy's BLAS differs from record/ode_step.c's products here (rows ok {mm}, {mv}): "
                    "the numpy fallback runs")


@needs_ode
@needs_debian_ode
@pytest.mark.slow
def test_an_ode_trial_is_16d7abfs_to_the_bit(tmp_path):
    from climb.record.runner import run_trial

    assert digest(run_trial(TrialConfig().with_overrides(TRIAL), tmp_path)) == GOLDEN_16D7ABF


@needs_ode
@needs_debian_ode
@pytest.mark.slow
@pytest.mark.parametrize("variant", ["cull_nothing", "numpy_belt_motion"])
def test_culling_and_the_numpy_fallback_change_nothing(variant, monkeypatch, tmp_path):
    """Colliding every pair gives the same trial (the culling skips only pairs that have no
    contact); so does computing every sprocket step's belt motion with numpy (the fallback
    when numpy's BLAS is not the shim's arithmetic)."""
    from climb.record import ode_world
    from climb.record.runner import run_trial

    if variant == "cull_nothing":
        build = ode_world.OdeWorld._build_step

        def build_no_cull(self):
            build(self)
            self._st.cull = 0

        monkeypatch.setattr(ode_world.OdeWorld, "_build_step", build_no_cull)
    else:
        monkeypatch.setattr(ode_world, "_rows_ok", (0, 0))
    assert digest(run_trial(TrialConfig().with_overrides(TRIAL), tmp_path)) == GOLDEN_16D7ABF


def _raw_16d7abf(w, only_ground: bool) -> list:
    """OdeWorld._raw at 16d7abf (numpy): the readers' oracle."""
    from climb.record.ode_world import _COL, GROUND, ROBOT, _cross
    from climb.record.sense import MIN_FORCE_N, RawContact

    n = w._st.n_contacts
    if n == 0:
        return []
    rows, pk = w._rows[:n], w._pair_of[:n]
    nrm = rows[:, _COL["normal"]:_COL["normal"] + 3]
    f1 = np.frombuffer(w._fb, dtype=np.float64).reshape(-1, 16)[:n, 0:3]  # the joint feedback rows
    fn = np.einsum("ij,ij->i", f1, nrm)
    t1 = rows[:, _COL["fdir1"]:_COL["fdir1"] + 3].copy()
    unset = ~w._pair_robot[pk]
    if not only_ground and unset.any():
        a = np.where(np.abs(nrm[unset, 0:1]) > 0.7, [[0.0, 1.0, 0.0]], [[1.0, 0.0, 0.0]])
        t = a - np.einsum("ij,ij->i", a, nrm[unset])[:, None] * nrm[unset]
        t1[unset] = t / np.linalg.norm(t, axis=1)[:, None]
    t2 = _cross(nrm, t1)
    fr1 = np.einsum("ij,ij->i", f1, t1)
    fr2 = np.einsum("ij,ij->i", f1, t2)
    pos = rows[:, _COL["pos"]:_COL["pos"] + 3].tolist()
    depth = rows[:, _COL["depth"]].tolist()
    nrm_l, t1_l, t2_l = nrm.tolist(), t1.tolist(), t2.tolist()
    fn_l, fr1_l, fr2_l = fn.tolist(), fr1.tolist(), fr2.tolist()
    out = []
    for i, k in enumerate(pk.tolist()):
        pr = w._pairs[k]
        if only_ground and (pr[4] != ROBOT or pr[6] != GROUND or fn_l[i] <= MIN_FORCE_N):
            continue
        out.append(RawContact(pr[4], pr[5], pr[6], "base", tuple(pos[i]), tuple(nrm_l[i]), -depth[i],
                              fn_l[i], fr1_l[i], tuple(t1_l[i]), fr2_l[i], tuple(t2_l[i])))
    return out


def _bits(value):
    """Floats as their hex (so -0.0 and 0.0 differ), in nested tuples and lists."""
    if isinstance(value, float):
        return value.hex()
    if isinstance(value, (tuple, list)):
        return tuple(_bits(v) for v in value)
    return value


@needs_ode
@needs_debian_ode
@pytest.mark.slow
def test_every_step_matches_16d7abfs_numpy(monkeypatch, tmp_path):
    """The real trial, stepped ODE step by ODE step through the shim's two halves: after
    each dCollide round, the belt motion it wrote (fdir1, motion1, motionN of every contact)
    is numpy's (`_belt_motion_np`, 16d7abf's arithmetic); after each physics step, the
    readers give 16d7abf's `_raw`; and the trial is the golden."""
    from climb.record import ode_world
    from climb.record.runner import run_trial

    _check_numpy_rows()
    c = ode_world._COL
    cols = [c["fdir1"], c["fdir1"] + 1, c["fdir1"] + 2, c["motion1"], c["motionN"]]
    seen = Counter()

    def checked_step(self):
        lib, p, st = self._step_lib, self._st_p, self._st
        for _ in range(self._n_sub):
            pending = lib.climb_ode_collide(p)
            n = st.n_contacts
            pk = self._pair_of[:n]
            robot = self._pair_robot[pk]
            spr = int((self._pair_kind[pk] == ode_world._SPROCKET).sum())
            if pending:
                seen["numpy"] += 1
                self._belt_motion_np(self._rows[:n], pk, robot)
            elif n and robot.any():
                oracle = self._rows[:n].copy()
                self._belt_motion_np(oracle, pk, robot)
                got = self._rows[:n, cols]
                assert (got.view(np.int64) == oracle[:, cols].view(np.int64)).all()
                seen["sprocket" if spr else "belt"] += 1
            lib.climb_ode_advance(p)
        for only_ground in (False, True):
            assert _bits(self._raw(only_ground)) == _bits(_raw_16d7abf(self, only_ground))
        seen["physics"] += 1

    monkeypatch.setattr(ode_world.OdeWorld, "step", checked_step)
    assert digest(run_trial(TrialConfig().with_overrides(TRIAL), tmp_path)) == GOLDEN_16D7ABF
    assert seen["sprocket"] >= 100 and seen["belt"] >= 1000 and seen["numpy"] == 0, seen
