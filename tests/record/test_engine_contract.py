"""The engine registry (climb/engines.py) and the contract checker (record/engines.py):
every registered engine keeps the contract, a world that breaks it is caught, and the
registry decides names, checks and trial ids as the config did before it existed."""

from __future__ import annotations

import dataclasses

import pytest

from climb.config import TrialConfig
from climb.engines import ENGINES, EngineSpec, engine_spec
from climb.errors import ConfigError
from climb.record import ode_binding
from climb.record.engines import EngineContractError, check_engine, make_world, world_class
from climb.record.pybullet_world import PybulletWorld

pytestmark = pytest.mark.slow


def _available(name: str) -> bool:
    return name != "ode" or ode_binding.available()


@pytest.mark.parametrize("name", list(ENGINES))
def test_every_registered_engine_keeps_the_contract(name):
    if not _available(name):
        pytest.skip("libode8 is not installed (apt-get install -y libode8)")
    assert check_engine(name) == []
    with make_world(TrialConfig().with_overrides({"physics.engine": name})) as w:
        assert type(w) is world_class(name) and w.engine_name == name


@pytest.mark.parametrize("name", list(ENGINES))
def test_a_world_builds_the_robot_geometry_once(name, monkeypatch):
    """The world, its URDF and (MuJoCo) its MJCF and geom links share one RobotGeometry."""
    if not _available(name):
        pytest.skip("libode8 is not installed (apt-get install -y libode8)")
    from climb.record.urdf import RobotGeometry

    built = []
    real = RobotGeometry.from_config.__func__

    def counted(cls, rc):
        built.append(rc)
        return real(cls, rc)

    monkeypatch.setattr(RobotGeometry, "from_config", classmethod(counted))
    with make_world(TrialConfig().with_overrides({"physics.engine": name})) as w:
        assert len(built) == 1 and w.geom == real(RobotGeometry, w.cfg.robot)


class _BrokenWorld(PybulletWorld):
    """pybullet, with three members that break the contract."""

    engine_name = "broken"

    def ground_points(self):
        return []  # drops the window's points: sensing would see no ground

    def robot_velocity(self):
        lin, ang = super().robot_velocity()
        return list(lin), ang  # not a tuple

    def obstacle_pose(self, i):
        pos, q = super().obstacle_pose(i)
        return pos, (2 * q[0], 2 * q[1], 2 * q[2], 2 * q[3])  # not a unit quaternion


@pytest.fixture
def broken_engine(monkeypatch):
    spec = dataclasses.replace(ENGINES["pybullet"], name="broken", label="broken",
                               world=f"{__name__}:_BrokenWorld")
    monkeypatch.setitem(ENGINES, "broken", spec)
    return spec


def test_a_world_that_breaks_the_contract_is_named_member_by_member(broken_engine):
    problems = check_engine("broken")
    text = "\n".join(problems)
    assert "ground_points() differs" in text
    assert "robot_velocity()" in text
    assert "obstacle 0 pose/velocity" in text
    assert not any("engine_name" in p for p in problems)  # its own name is the registered one


def test_a_world_that_cannot_be_imported_is_one_error(monkeypatch):
    monkeypatch.setitem(ENGINES, "nowhere", dataclasses.replace(ENGINES["pybullet"], name="nowhere",
                                                               world="climb.record.no_such_world:W"))
    with pytest.raises(EngineContractError, match="cannot import its world climb.record.no_such_world:W"):
        check_engine("nowhere")


def test_an_unknown_engine_is_refused_with_the_closest_names():
    with pytest.raises(ConfigError, match=r"physics.engine = 'mojuco': must be one of pybullet, mujoco, ode"
                                          r" \(did you mean mujoco\?\)"):
        TrialConfig().with_overrides({"physics.engine": "mojuco"})
    with pytest.raises(ConfigError, match="did you mean ode"):
        engine_spec("odee")


def test_what_an_engine_cannot_model_is_its_spec_check():
    with pytest.raises(ConfigError, match="ODE's friction is a pyramid only"):
        TrialConfig().with_overrides({"physics.engine": "ode", "physics.friction_model": "cone"})
    with pytest.raises(ConfigError, match="only \"belt\" is modelled in MuJoCo"):
        TrialConfig().with_overrides({"physics.engine": "mujoco", "robot.track_model": "wheels"})
    TrialConfig().with_overrides({"robot.track_model": "wheels"})  # pybullet models wheels


def test_trial_ids_are_those_of_the_config_before_the_registry():
    """Recorded at 16d7abf, before each engine's section rule moved into its spec."""
    def tid(**kw):
        return TrialConfig().with_overrides(kw).trial_id

    assert tid() == "859e204747c1"
    assert tid(**{"physics.engine": "ode"}) == "b2def0d6269c"
    assert tid(**{"physics.engine": "mujoco"}) == "e1d683cd434c"
    assert tid(**{"pybullet.contact_stiffness_n_m": 1e5}) == "82fdd8f08739"
    # an ODE field changed away from its default enters the id of a pybullet trial too
    assert tid(**{"ode.iterations": 20}) != tid()


def test_a_fourth_engine_is_one_registration(monkeypatch):
    """Registering a spec is all config needs: the name is valid, its check runs."""
    def refuse_slopes(cfg):
        if cfg.ground.slope_deg:
            raise ConfigError("ground.slope_deg: the toy engine has flat ground only")

    monkeypatch.setitem(ENGINES, "toy", EngineSpec(
        name="toy", label="Toy", world=f"{__name__}:_BrokenWorld", version=lambda: "1.0",
        install_hint="none", check=refuse_slopes))
    assert TrialConfig().with_overrides({"physics.engine": "toy"}).physics.engine == "toy"
    with pytest.raises(ConfigError, match="flat ground only"):
        TrialConfig().with_overrides({"physics.engine": "toy", "ground.slope_deg": 5.0})
