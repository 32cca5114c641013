"""Fixtures for the estimator library tests: a small generated MJCF and the bundled robots."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
for _p in (ROOT, Path(__file__).resolve().parent):  # the package, and estimator_states.py
    if str(_p) not in sys.path:
        sys.path.insert(0, str(_p))

from balance_estimators.robot import Robot, load_robot  # noqa: E402

MODELS = ROOT / "sim_bridge" / "models"

SMALL_MJCF = """<mujoco model="small_biped">
  <option gravity="0 0 -9.81" timestep="0.002"/>
  <worldbody>
    <geom name="floor" type="plane" size="5 5 0.1"/>
    <body name="pelvis" pos="0 0 0.9">
      <freejoint name="root"/>
      <inertial pos="0.01 0 0.05" mass="10" diaginertia="0.2 0.15 0.1"/>
{legs}
    </body>
  </worldbody>
</mujoco>
"""

LEG = """      <body name="{s}_thigh" pos="0 {y} -0.05">
        <joint name="{s}_hip_pitch" type="hinge" axis="0 1 0"/>
        <joint name="{s}_hip_roll" type="hinge" axis="1 0 0"/>
        <inertial pos="0 0 -0.2" mass="3" diaginertia="0.04 0.04 0.005"/>
        <body name="{s}_shin" pos="0 0 -0.4">
          <joint name="{s}_knee" type="hinge" axis="0 1 0"/>
          <inertial pos="0 0 -0.2" mass="2" diaginertia="0.03 0.03 0.003"/>
          <body name="{s}_foot" pos="0 0 -0.4">
            <joint name="{s}_ankle" type="hinge" axis="0 1 0"/>
            <inertial pos="0.03 0 -0.02" mass="1" diaginertia="0.002 0.004 0.004"/>
            <geom name="{s}_sole" type="box" size="0.1 0.05 0.02" pos="0.03 0 -0.03"/>
          </body>
        </body>
      </body>"""


@pytest.fixture(scope="session")
def small_mjcf(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 2-leg, 8-hinge MJCF with two-joint bodies (Pinocchio composites), 22 kg."""
    legs = LEG.format(s="left", y=0.1) + "\n" + LEG.format(s="right", y=-0.1)
    path = tmp_path_factory.mktemp("models") / "small_biped.xml"
    path.write_text(SMALL_MJCF.format(legs=legs))
    return path


@pytest.fixture(scope="session")
def small_robot(small_mjcf: Path) -> Robot:
    """The small generated robot, loaded."""
    return load_robot(small_mjcf)


def _bundled(name: str) -> Path:
    path = MODELS / f"{name}.xml"
    if not path.is_file():
        pytest.skip(f"{path} not committed yet")
    return path


@pytest.fixture(scope="session")
def biped_path() -> Path:
    """sim_bridge/models/biped.xml (14-DoF, ~30 kg)."""
    return _bundled("biped")


@pytest.fixture(scope="session")
def humanoid_path() -> Path:
    """sim_bridge/models/humanoid.xml (≥25 DoF)."""
    return _bundled("humanoid")


@pytest.fixture(scope="session")
def biped(biped_path: Path) -> Robot:
    """The bundled biped, loaded."""
    return load_robot(biped_path)


@pytest.fixture(scope="session")
def humanoid(humanoid_path: Path) -> Robot:
    """The bundled humanoid, loaded."""
    return load_robot(humanoid_path)
