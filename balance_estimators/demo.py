"""`make demo`: the balance estimators on robot states bundled with the repository.

Loads the bundled biped (sim_bridge/models/biped.xml) on its standing keyframe, gives the
floating base the velocities listed in ``balance_estimators/data/demo_states.yaml`` (as if
just pushed), runs the full estimator suite (ICP, DCM, FPE, 3D FPE, GFPE, SFPE) and prints
each balance point, whether it says a step is needed, and the SFPE energies.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

__all__ = ["main"]

ROOT = Path(__file__).resolve().parent.parent
STATES = Path(__file__).resolve().parent / "data" / "demo_states.yaml"


def main(argv: list[str] | None = None) -> int:
    """Print the balance points of every bundled state; return 0."""
    parser = argparse.ArgumentParser(prog="balance-demo", description=__doc__.splitlines()[0])
    parser.add_argument("--states", type=Path, default=STATES, help="YAML file of states")
    args = parser.parse_args(argv)
    try:
        import mujoco
        import numpy as np
        import yaml

        from balance_estimators.robot import mujoco_to_pinocchio
        from balance_estimators.suite import ESTIMATORS, estimator_from_yaml
    except ImportError as exc:
        print(
            f"balance-demo: not set up ({exc}); run `make demo` from the repository.",
            file=sys.stderr,
        )
        return 2

    spec = yaml.safe_load(args.states.read_text())
    model_path = ROOT / "sim_bridge" / "models" / f"{spec['model']}.xml"
    estimator = estimator_from_yaml(ROOT / "config" / "estimator.yaml")
    model = mujoco.MjModel.from_xml_path(str(model_path))
    data = mujoco.MjData(model)
    key = model.key(spec["keyframe"]).id
    print(
        f"balance_estimation demo: {spec['model']} on keyframe '{spec['keyframe']}', "
        f"mass {estimator.robot.mass:.2f} kg\n"
    )
    for state in spec["states"]:
        mujoco.mj_resetDataKeyframe(model, data, key)
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, data.qpos[3:7])
        data.qvel[0:3] = state["linear"]  # world frame
        data.qvel[3:6] = rot.reshape(3, 3).T @ np.asarray(
            state["angular"], dtype=float
        )  # body frame
        rs = mujoco_to_pinocchio(estimator.robot, data.qpos, data.qvel)
        r = estimator.estimate(rs.q, rs.v, contacts=(True, True))
        v = r.com_velocity
        print(
            f"== {state['name']}: COM ({r.com[0]:+.3f}, {r.com[1]:+.3f}, {r.com[2]:.3f}) m, "
            f"v_C ({v[0]:+.2f}, {v[1]:+.2f}, {v[2]:+.2f}) m/s"
        )
        print(f"   {'point':7s} {'x [m]':>8s} {'y [m]':>8s}  {'step?':5s}  status")
        for name in ESTIMATORS:
            p = getattr(r, name)
            print(
                f"   {name:7s} {p.point[0]:+8.3f} {p.point[1]:+8.3f}  {'STEP' if p.step_needed else '-':5s}  "
                f"{p.status.name}{'' if p.valid else ' (invalid)'}"
            )
        print(
            f"   SFPE: E0 = {r.sfpe_energy:.2f} J, m g l0 = {r.sfpe_threshold:.2f} J, "
            f"alpha = {r.sfpe_alpha:.3f} rad; compute {r.compute_time * 1e6:.0f} us\n"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
