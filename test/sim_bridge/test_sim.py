"""The in-process simulation: standing, pushes, contact wrenches, determinism, bad input.

Real MuJoCo physics throughout (no mocks); durations are simulated seconds.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from balance_estimators.errors import SimError, StateError
from balance_estimators.robot import load_robot
from sim_bridge.contacts import ContactExtractor, Contacts
from sim_bridge.sim import MODELS_DIR, Pacing, Simulation

G = 9.81


def _sole_polygon(sim: Simulation, foot: str) -> np.ndarray:
    """World corners (4, 2) of a foot's contact rectangle (the lowest points of its spheres)."""
    m, d = sim.model, sim.data
    body = m.body(foot).id
    pts = [
        d.geom_xpos[g] - np.array([0.0, 0.0, m.geom_size[g, 0]])
        for g in range(m.ngeom)
        if m.geom_bodyid[g] == body and m.geom_contype[g] & 1
    ]
    return np.array(pts)[:, :2]


def _inside_hull(point: np.ndarray, pts: np.ndarray, margin: float = 1e-9) -> bool:
    """Whether the 2-D point lies in the convex hull of ``pts`` (gift wrapping, tiny n)."""
    c = pts.mean(axis=0)
    order = np.argsort(np.arctan2(pts[:, 1] - c[1], pts[:, 0] - c[0]))
    hull = pts[order]
    for a, b in zip(hull, np.roll(hull, -1, axis=0), strict=True):
        cross = (b[0] - a[0]) * (point[1] - a[1]) - (b[1] - a[1]) * (point[0] - a[0])
        if cross < -margin:
            return False
    return True


@pytest.mark.parametrize("name", ["biped", "humanoid"])
def test_standing_hold_does_not_fall(name: str) -> None:
    """Holding the standing keyframe's joint angles for 10 s keeps the robot up, feet down.

    Pelvis height stays within 2 cm of the keyframe, both feet stay in contact at every
    sampled instant, and nothing but the feet touches the ground.
    """
    sim = Simulation(name, keyframe="standing")
    z0 = sim.base_state().position[2]
    sim.set_command(sim.joint_states().positions)
    for _ in range(100):
        sim.step(100)
        c = sim.contacts()
        assert abs(sim.base_state().position[2] - z0) < 0.02
        assert all(f.in_contact for f in c.feet)
        assert np.all(c.other_force == 0.0)
    assert sim.time == pytest.approx(10.0)


def test_single_support_keyframe_holds() -> None:
    """The humanoid holds single_support_left for 2 s: only the left foot touches, no fall."""
    sim = Simulation("humanoid", keyframe="single_support_left")
    z0 = sim.base_state().position[2]
    for _ in range(20):
        sim.step(100)
        c = sim.contacts()
        assert c.foot("left_foot").in_contact and not c.foot("right_foot").in_contact
        assert abs(sim.base_state().position[2] - z0) < 0.02
        assert _inside_hull(c.cop[:2], _sole_polygon(sim, "left_foot"))


def test_push_impulse_floating_without_gravity() -> None:
    """With gravity off and the robot in the air, a 50 N × 0.1 s push at an offset point on
    the torso changes total linear momentum (m × subtree COM velocity) by F·T within 2 %."""
    sim = Simulation("biped")
    sim.model.opt.gravity[:] = 0.0
    sim.data.qpos[2] += 1.0
    sim.forward()
    _, v0 = sim.center_of_mass()
    rec = sim.apply_push("torso", [10.0, 50.0, -5.0], [0.05, 0.02, 0.06], 0.1)
    sim.step(150)
    _, v1 = sim.center_of_mass()
    assert sim.contacts().normal_force == 0.0
    dp = sim.total_mass * (v1 - v0)
    impulse = rec.impulse
    np.testing.assert_allclose(impulse, [1.0, 5.0, -0.5], rtol=1e-12)
    # measured ≈ 0.1 %: the semi-implicit step conserves momentum only to O(Δt) because the
    # COM Jacobian changes with q inside the step, and the servo damping is implicit
    assert np.linalg.norm(dp - impulse) / np.linalg.norm(impulse) < 0.02


def test_push_impulse_standing_balances_ground_and_gravity() -> None:
    """Standing, Δ(linear momentum) over 0.3 s = push impulse + Σ contact force·Δt + m g T.

    The contact forces come from the per-step foot contact extraction, so this also checks
    that extraction is complete (every ground force is accounted for).
    """
    sim = Simulation("biped")
    sim.step(500)
    _, v0 = sim.center_of_mass()
    rec = sim.apply_push("torso", [0.0, 50.0, 0.0], [0.0, 0.0, 0.0], 0.1)
    ground = np.zeros(3)
    n = 300
    for _ in range(n):
        sim.step()
        ground += sim.contacts().total_force * sim.timestep
    _, v1 = sim.center_of_mass()
    gravity = np.array([0.0, 0.0, -G]) * sim.total_mass * n * sim.timestep
    dp = sim.total_mass * (v1 - v0)
    predicted = rec.impulse + ground + gravity
    assert np.linalg.norm(dp - predicted) / np.linalg.norm(rec.impulse) < 0.02
    assert abs(ground[1]) > 0.1  # the ground did resist: the test is not trivial


@pytest.mark.parametrize(
    ("name", "key"), [("biped", "standing"), ("biped", "staggered"), ("humanoid", "standing")]
)
def test_rest_contact_wrench_and_cop(name: str, key: str) -> None:
    """At rest on a keyframe: Σ contact F_z = m g within 1 %, each foot's COP inside its sole
    rectangle, the combined COP inside the support polygon (hull of both soles)."""
    sim = Simulation(name, keyframe=key)
    sim.step(1000)
    c = sim.contacts()
    fz = sum(f.force[2] for f in c.feet)
    assert abs(fz - sim.total_mass * G) / (sim.total_mass * G) < 0.01
    corners = []
    for f in c.feet:
        poly = _sole_polygon(sim, f.name)
        corners.append(poly)
        assert f.in_contact and f.num_points == 4
        assert _inside_hull(f.cop[:2], poly)
    assert _inside_hull(c.cop[:2], np.vstack(corners))


@pytest.mark.parametrize("pushed_foot", [False, True])
def test_contact_extraction_matches_mj_contact_force(pushed_foot: bool) -> None:
    """Foot wrenches equal a direct sum over mj_contactForce (world frame), torque about the
    sole centre, and the COP equals the normal-force weighted mean of the contact points.

    Checked for both extraction paths: the C wrench path (cfrc_ext) used when no foot is
    pushed, and the per-contact numpy path used when a push acts on a foot.
    """
    sim = Simulation("biped", keyframe="staggered")
    sim.apply_push("torso", [30.0, 20.0, 0.0], duration=0.05)
    if pushed_foot:
        sim.apply_push("left_foot", [0.0, 0.0, 15.0], [0.05, 0.0, -0.04], duration=0.05)
    sim.step(30)
    m, d = sim.model, sim.data
    c: Contacts = sim.contacts()
    extractor = ContactExtractor(m, ("left_foot", "right_foot"))
    other_path = extractor.extract(d, feet_pushed=True)  # always the per-contact path
    for k, f in enumerate(c.feet):
        body = m.body(f.name).id
        F, tau, wsum, wpos = np.zeros(3), np.zeros(3), 0.0, np.zeros(3)
        for i in range(d.ncon):
            con = d.contact[i]
            owners = m.geom_bodyid[con.geom]
            if body not in owners:
                continue
            out = np.zeros(6)
            mujoco.mj_contactForce(m, d, i, out)
            fw = con.frame.reshape(3, 3).T @ out[:3]
            sign = 1.0 if owners[1] == body else -1.0
            F += sign * fw
            tau += sign * np.cross(con.pos - f.reference, fw)
            wsum += out[0]
            wpos += out[0] * con.pos
        assert wsum > 10.0
        np.testing.assert_allclose(f.force, F, atol=1e-9)
        np.testing.assert_allclose(f.torque, tau, atol=1e-9)
        np.testing.assert_allclose(f.cop, wpos / wsum, atol=1e-12)
        np.testing.assert_allclose(f.reference, d.site(f.name.replace("foot", "sole")).xpos)
        np.testing.assert_allclose(other_path.forces[k], F, atol=1e-9)
        np.testing.assert_allclose(other_path.torques[k], tau, atol=1e-9)


def test_pyramidal_cone_fallback_matches_mj_contact_force() -> None:
    """With pyramidal friction cones (efc_force is not the contact-frame force) the extractor
    falls back to mj_contactForce; the foot wrench still sums to the reference and to m g."""
    sim = Simulation("biped")
    sim.model.opt.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL
    sim.step(300)
    m, d = sim.model, sim.data
    c = sim.contacts()  # the simulation's own extractor notices the changed cone
    total = np.zeros(3)
    out = np.zeros(6)
    for i in range(d.ncon):
        mujoco.mj_contactForce(m, d, i, out)
        total += d.contact[i].frame.reshape(3, 3).T @ out[:3]
    np.testing.assert_allclose(c.forces.sum(axis=0), total, atol=1e-9)
    assert abs(total[2] - sim.total_mass * G) / (sim.total_mass * G) < 0.01


def test_observing_does_not_perturb_physics() -> None:
    """Reading contacts/state every step leaves the trajectory bit-identical to not reading."""
    a, b = Simulation("biped"), Simulation("biped")
    for sim in (a, b):
        sim.apply_push("torso", [40.0, 0.0, 0.0], duration=0.05)
    for _ in range(100):
        a.step()
        a.state()
    b.step(100)
    assert np.array_equal(a.data.qpos, b.data.qpos) and np.array_equal(a.data.qvel, b.data.qvel)


def _scripted_run(sim: Simulation, bad: bool) -> tuple[np.ndarray, np.ndarray]:
    """Drive ``sim`` with a fixed command/push script; with ``bad``, interleave rejected calls."""
    q0 = sim.joint_states().positions
    names = list(sim.joint_names)
    sim.apply_push("torso", [40.0, -30.0, 0.0], [0.0, 0.02, 0.05], 0.08, start_time=0.05)
    for k in range(40):
        if bad:
            _all_bad_calls(sim)
        target = q0 + 0.05 * np.sin(0.3 * k + np.arange(len(q0)))
        sim.set_command(target[:7], names=names[:7], velocities=np.zeros(7), efforts=np.ones(7))
        sim.set_command(target[7:], names=names[7:])
        sim.step(10)
    return sim.data.qpos.copy(), sim.data.qvel.copy()


def _all_bad_calls(sim: Simulation) -> None:
    """Every malformed call the API must reject, each checked for a clear message."""
    n = len(sim.joint_names)
    cases = [
        (SimError, "not in the model", lambda: sim.apply_push("tail", [1, 0, 0], duration=0.1)),
        (SimError, "duration", lambda: sim.apply_push("torso", [1, 0, 0], duration=-0.1)),
        (SimError, "duration", lambda: sim.apply_push("torso", [1, 0, 0], duration=0.0)),
        (SimError, "duration", lambda: sim.apply_push("torso", [1, 0, 0], duration=float("nan"))),
        (SimError, "duration", lambda: sim.apply_push("torso", [1, 0, 0], duration=11.0)),
        (SimError, "finite", lambda: sim.apply_push("torso", [float("nan"), 0, 0])),
        (SimError, "10000", lambda: sim.apply_push("torso", [2e4, 0, 0])),
        (SimError, "3 numbers", lambda: sim.apply_push("torso", [1, 0])),
        (SimError, "before the current", lambda: sim.apply_push("torso", [1, 0, 0], start_time=-1)),
        (StateError, "not in the model", lambda: sim.set_command([0.1], names=["left_tail"])),
        (StateError, "length 2", lambda: sim.set_command([0.1], names=list(sim.joint_names[:2]))),
        (StateError, f"length {n}", lambda: sim.set_command(np.zeros(n - 1))),
        (StateError, "finite", lambda: sim.set_command(np.full(n, np.nan))),
        (StateError, "finite", lambda: sim.set_command(np.zeros(n), efforts=np.full(n, np.inf))),
        (StateError, "length", lambda: sim.set_command(np.zeros(n), velocities=np.zeros(3))),
        (StateError, "repeat", lambda: sim.set_command([0, 0], names=["left_knee", "left_knee"])),
        (StateError, "string", lambda: sim.set_command([0.0], names="left_knee")),  # type: ignore[arg-type]
        (SimError, "positive integer", lambda: sim.step(0)),
        # absurd magnitudes: MuJoCo would ignore every control (|ctrl| > 1e10 is "bad")
        (StateError, r"within ±10000 rad; entries \[0\]", lambda: sim.set_command(np.r_[1e11, np.zeros(n - 1)])),
        (StateError, "within ±1000 rad/s", lambda: sim.set_command([0.6], ["left_knee"], [2e3])),
        (StateError, "within ±1e\\+06 N·m", lambda: sim.set_command([0.6], ["left_knee"], efforts=[-1e7])),
        (SimError, "point .* <= 1 m; got 5 m", lambda: sim.apply_push("left_foot", [0, 0, 1e4], [0, 5.0, 0])),
        (SimError, "half a timestep", lambda: sim.apply_push("torso", [1, 0, 0], duration=1e-5)),
        (SimError, "duration", lambda: sim.run(True)),
        (SimError, "every", lambda: sim.run(0.01, every=True)),
    ]  # fmt: skip
    before = sim.command
    for exc, text, call in cases:
        with pytest.raises(exc, match=text):
            call()
    after = sim.command
    for a, b in ((before.positions, after.positions), (before.efforts, after.efforts)):
        assert np.array_equal(a, b)  # the previous command stays in force


def test_lockstep_is_bit_identical() -> None:
    """Two runs with the same commands and pushes give bit-identical qpos and qvel."""
    a = _scripted_run(Simulation("biped"), bad=False)
    b = _scripted_run(Simulation("biped"), bad=False)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


def test_bad_input_is_rejected_and_harmless() -> None:
    """Malformed pushes/commands raise SimError/StateError naming what was expected, and the
    simulation then gives exactly the trajectory it gives when those calls never happened."""
    clean = _scripted_run(Simulation("biped"), bad=False)
    sim = Simulation("biped")
    dirty = _scripted_run(sim, bad=True)
    assert np.array_equal(clean[0], dirty[0]) and np.array_equal(clean[1], dirty[1])
    assert len(sim.pushes) == 1


def test_reset_repeats_the_run() -> None:
    """reset() restores keyframe, time 0 and step 0; the same script then repeats bit-exactly."""
    sim = Simulation("biped")
    a = _scripted_run(sim, bad=False)
    sim.reset()
    assert sim.step_count == 0 and sim.time == 0.0 and sim.pushes == ()
    b = _scripted_run(sim, bad=False)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


def test_pacing_does_not_change_physics() -> None:
    """run() under REALTIME and FAST pacing and step() give the same bit-exact trajectory."""
    finals = []
    for mode in (Pacing.REALTIME, Pacing.FAST, None):
        sim = Simulation("biped")
        sim.apply_push("torso", [20.0, 0.0, 0.0], duration=0.01)
        if mode is None:
            sim.step(30)
        else:
            stats = sim.run(0.03, pacing=mode, every=7)
            assert stats.steps == 30
        finals.append(sim.data.qpos.copy())
    assert all(np.array_equal(finals[0], f) for f in finals[1:])


@pytest.mark.parametrize("name", ["biped", "humanoid"])
def test_joint_names_and_order_match_model(name: str) -> None:
    """Exposed joint names are the model's hinge joints in MJCF order (= Pinocchio's), and
    positions/velocities are read from those joints' qpos/qvel addresses."""
    sim = Simulation(name)
    m = sim.model
    assert sim.joint_names == tuple(m.joint(j).name for j in range(1, m.njnt))
    assert sim.joint_names == load_robot(MODELS_DIR / f"{name}.xml").joint_names
    sim.data.qvel[6:] = np.linspace(-1, 1, m.nv - 6)
    js = sim.joint_states()
    for i, jn in enumerate(js.names):
        assert js.positions[i] == sim.data.qpos[m.jnt_qposadr[m.joint(jn).id]]
        assert js.velocities[i] == sim.data.qvel[m.jnt_dofadr[m.joint(jn).id]]


def test_base_state_frames() -> None:
    """BaseState: linear velocity of the pelvis origin in WORLD, angular velocity in BODY
    frame, quaternion (w, x, y, z) — checked against mj_objectVelocity on a tumbling base."""
    sim = Simulation("biped")
    sim.model.opt.gravity[:] = 0.0
    sim.data.qpos[2] += 1.0
    sim.data.qpos[3:7] = [0.9, 0.1, -0.3, 0.2]
    sim.data.qpos[3:7] /= np.linalg.norm(sim.data.qpos[3:7])
    sim.data.qvel[:6] = [0.3, -0.2, 0.5, 1.0, -2.0, 0.7]
    sim.step(20)
    b = sim.base_state()
    m = sim.model
    scratch = mujoco.MjData(m)
    scratch.qpos[:], scratch.qvel[:] = sim.data.qpos, sim.data.qvel
    mujoco.mj_forward(m, scratch)
    world = np.zeros(6)
    mujoco.mj_objectVelocity(m, scratch, mujoco.mjtObj.mjOBJ_BODY, m.body("pelvis").id, world, 0)
    local = np.zeros(6)
    mujoco.mj_objectVelocity(m, scratch, mujoco.mjtObj.mjOBJ_BODY, m.body("pelvis").id, local, 1)
    np.testing.assert_allclose(b.linear_velocity, world[3:], atol=1e-12)
    np.testing.assert_allclose(b.angular_velocity, local[:3], atol=1e-12)
    np.testing.assert_allclose(b.angular_velocity_world, world[:3], atol=1e-12)
    np.testing.assert_allclose(b.linear_velocity_body, local[3:], atol=1e-12)
    np.testing.assert_allclose(b.rotation.ravel(), scratch.xmat[m.body("pelvis").id], atol=1e-12)
    np.testing.assert_allclose(b.orientation_xyzw, np.roll(b.orientation, -1))


def test_servo_law_and_torque_limit() -> None:
    """Exposed efforts follow τ = clamp(kp(q*−q) + kd(q̇*−q̇) + τ_ff, ±τ_max) of the state the
    step started from; a far target saturates at the actuator's torque limit."""
    sim = Simulation("biped")
    sim.step(200)
    kp, kd = sim.gains
    lim = sim.torque_limits
    js0 = sim.joint_states()
    target = js0.positions + 0.01
    vt = np.full(len(target), 0.2)
    ff = np.linspace(-1.0, 1.0, len(target))
    sim.set_command(target, velocities=vt, efforts=ff)
    sim.step()
    expected = np.clip(kp * (target - js0.positions) + kd * (vt - js0.velocities) + ff, -lim, lim)
    np.testing.assert_allclose(sim.joint_states().efforts, expected, atol=1e-9)
    knee = sim.joint_names.index("left_knee")
    sim.set_command([3.0], names=["left_knee"])
    sim.step()
    assert sim.joint_states().efforts[knee] == pytest.approx(lim[knee])


def test_push_script_from_yaml(tmp_path: Path) -> None:
    """A YAML push script is scheduled on the step grid, recorded as ground truth, and
    scheduled again after reset; the pushes it describes move the robot."""
    script = tmp_path / "pushes.yaml"
    script.write_text(
        "pushes:\n"
        "  - {time: 0.02, body: torso, force: [0, 60, 0], point: [0, 0, 0.05], duration: 0.05}\n"
        "  - {time: 0.01, body: pelvis, force: [-20, 0, 0], duration: 0.0204}\n"
    )
    sim = Simulation("biped")
    recs = sim.load_pushes(script)
    assert [r.body for r in sim.pushes] == ["pelvis", "torso"]
    assert [r.start_step for r in recs] == [10, 20]
    assert sim.applied_pushes == ()
    assert recs[0].duration == pytest.approx(0.020) and recs[0].num_steps == 20
    assert all(r.source == "script" for r in recs)
    y0 = sim.center_of_mass()[1][1]
    sim.step(15)
    assert [r.body for r in sim.applied_pushes] == ["pelvis"]
    sim.step(85)
    assert sim.center_of_mass()[1][1] - y0 > 0.05
    sim.reset()
    assert [r.start_step for r in sim.pushes] == [10, 20]


def test_time_and_step_count() -> None:
    """After n steps time is exactly n·Δt and step_count is n; the timestep parameter works."""
    sim = Simulation("biped", timestep=0.002)
    sim.step(7)
    sim.step()
    assert sim.step_count == 8 and sim.time == 8 * 0.002 and sim.timestep == 0.002


def _momenta(sim: Simulation) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(COM, linear momentum, angular momentum about the COM) of the current state."""
    m = sim.model
    s = mujoco.MjData(m)
    s.qpos[:], s.qvel[:] = sim.data.qpos, sim.data.qvel
    mujoco.mj_forward(m, s)
    mujoco.mj_subtreeVel(m, s)
    return s.subtree_com[1].copy(), sim.total_mass * s.subtree_linvel[1], s.subtree_angmom[1].copy()


def test_push_point_offset_adds_the_lever_torque() -> None:
    """A one-step push at a body-frame point off the COM changes the angular momentum about
    the whole-body COM by (p_w − c) × F Δt (xfrc_applied acts at the body COM, so the offset
    must enter as a torque), and the linear momentum by F Δt; gravity off, in the air."""
    sim = Simulation("biped")
    sim.model.opt.gravity[:] = 0.0
    sim.data.qpos[2] += 1.0
    sim.forward()
    c0, p0, L0 = _momenta(sim)
    F = np.array([0.0, 400.0, 100.0])
    point = np.array([0.07, -0.05, 0.08])  # body frame of the torso
    torso = sim.model.body("torso").id
    p_w = sim.data.xpos[torso] + sim.data.xmat[torso].reshape(3, 3) @ point
    sim.apply_push("torso", F, point, duration=sim.timestep)
    sim.step()
    _, p1, L1 = _momenta(sim)
    dt = sim.timestep
    # momentum is measured at q(t+Δt) but integrated with M(q(t)): an O(Δt·v²) difference
    assert np.linalg.norm(p1 - p0 - F * dt) / np.linalg.norm(F * dt) < 1e-3
    expected = np.cross(p_w - c0, F) * dt
    assert np.linalg.norm(L1 - L0 - expected) / np.linalg.norm(expected) < 0.01


@pytest.mark.parametrize(
    ("name", "key"),
    [
        ("biped", "standing"),
        ("biped", "staggered"),
        ("humanoid", "standing"),
        ("humanoid", "single_support_left"),
    ],
)
def test_reset_starts_at_rest(name: str, key: str) -> None:
    """After reset() the keyframe is in static equilibrium: the servos' feed-forward is the
    inverse-dynamics holding torque, so Σ F_z = m g within 0.5 % from the first step and the
    pelvis moves less than 0.1 mm and 1e-3 m/s over 1 s."""
    sim = Simulation(name, keyframe=key)
    p0 = sim.base_state().position
    mg = sim.total_mass * G
    assert abs(sim.contacts().forces[:, 2].sum() - mg) / mg < 0.005
    for _ in range(10):
        sim.step(100)
        assert abs(sim.contacts().forces[:, 2].sum() - mg) / mg < 0.005
    assert np.linalg.norm(sim.base_state().position - p0) < 1e-4
    assert np.abs(sim.data.qvel).max() < 1e-3


_FOOT_ON_FOOT = """
<mujoco>
  <!-- both feet need a joint: bodies welded together are one body to the collision filter -->
  <option timestep="0.001" cone="elliptic"/>
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1" condim="3"/>
    <body name="base" pos="0 0 0.025">
      <freejoint/>
      <geom type="box" size="0.02 0.02 0.02" pos="0 0 0.3" mass="1" contype="0" conaffinity="0"/>
      <body name="right_foot">
        <joint name="slide" type="slide" axis="1 0 0" range="-0.001 0.001"/>
        <geom name="right_sole" type="box" size="0.09 0.05 0.025" mass="1" condim="3"/>
      </body>
      <body name="left_foot" pos="0 0 0.06">
        <joint name="lift" type="slide" axis="0 0 1"/>
        <geom name="left_sole" type="box" size="0.05 0.03 0.01" mass="0.5" condim="3"/>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


def test_a_foot_resting_on_the_other_is_not_ground_contact() -> None:
    """One foot resting on the other foot of the same robot: that contact is internal, so the
    upper foot is not in contact and the lower one carries the whole weight (m g)."""
    m = mujoco.MjModel.from_xml_string(_FOOT_ON_FOOT)
    d = mujoco.MjData(m)
    for _ in range(500):
        mujoco.mj_step(m, d)
    pairs = {frozenset(m.geom_bodyid[d.contact.geom[i]]) for i in range(d.ncon)}
    assert frozenset({m.body("left_foot").id, m.body("right_foot").id}) in pairs
    weight = float(np.sum(m.body_mass)) * G
    c = ContactExtractor(m, ("left_foot", "right_foot")).extract(d)
    left, right = c.foot("left_foot"), c.foot("right_foot")
    assert not left.in_contact and left.normal_force == 0.0
    assert right.in_contact
    np.testing.assert_allclose(right.force, [0.0, 0.0, weight], atol=1e-6 * weight)
    np.testing.assert_allclose(c.other_force, 0.0, atol=1e-9)
    m.opt.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL  # the numpy path gives the same
    mujoco.mj_forward(m, d)
    p = ContactExtractor(m, ("left_foot", "right_foot")).extract(d)
    assert not p.foot("left_foot").in_contact and p.foot("right_foot").in_contact


def test_biped_legs_collide_with_each_other_not_the_sole_boxes_with_the_floor() -> None:
    """The biped's feet cannot pass through each other (left-leg geoms collide with right-leg
    geoms), while the floor still touches only the sole spheres among the foot geoms."""
    m = Simulation("biped").model

    def collide(a: int, b: int) -> bool:
        return bool(
            m.geom_contype[a] & m.geom_conaffinity[b] or m.geom_contype[b] & m.geom_conaffinity[a]
        )

    def geoms(body: str) -> list[int]:
        return [g for g in range(m.ngeom) if m.geom_bodyid[g] == m.body(body).id]

    floor = m.geom("floor").id
    for side, other in (("left", "right"), ("right", "left")):
        for g in geoms(f"{side}_foot") + geoms(f"{side}_shank") + geoms(f"{side}_thigh"):
            hits = geoms(f"{other}_foot") + geoms(f"{other}_shank") + geoms(f"{other}_thigh")
            assert all(collide(g, h) for h in hits), m.geom(g).name
            own = geoms(f"{side}_foot") + geoms(f"{side}_shank") + geoms(f"{side}_thigh")
            assert not any(collide(g, h) for h in own if m.geom_bodyid[h] != m.geom_bodyid[g])
        assert not collide(m.geom(f"{side}_sole_box").id, floor)
        spheres = [
            g for g in geoms(f"{side}_foot") if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE
        ]
        assert len(spheres) == 4 and all(collide(g, floor) for g in spheres)


def test_position_targets_are_clipped_to_the_joint_range() -> None:
    """A position target outside a limited joint's range is held at the nearest limit (the
    knee's range is [0, 2.3] rad), the call returns what it clipped, and the trajectory is
    the one of the command at the limit; a target inside the range is held as given."""
    sim, ref = Simulation("biped"), Simulation("biped")
    knee = sim.joint_names.index("left_knee")
    clipped = sim.set_command([4.3, -0.2], ["left_knee", "right_knee"])
    assert clipped == (
        "left_knee position target 4.3 rad clipped to 2.3",
        "right_knee position target -0.2 rad clipped to 0",
    )
    assert sim.command.positions[knee] == 2.3
    assert ref.set_command([2.3, 0.0], ["left_knee", "right_knee"]) == ()
    sim.step(200)
    ref.step(200)
    assert np.array_equal(sim.data.qpos, ref.data.qpos)
    assert sim.set_command([1.1], ["left_knee"]) == () and sim.command.positions[knee] == 1.1


def test_huge_position_target_is_refused_and_never_reaches_mujoco() -> None:
    """1e11 rad on one joint is refused (MuJoCo would warn "huge value in CTRL" and ignore
    every joint's control): the previous command stays, MuJoCo never flags a bad control,
    and the trajectory equals the one of a run that never got it."""
    sim, ref = Simulation("biped"), Simulation("biped")
    q = sim.command.positions.copy()
    q[0] = 1e11
    with pytest.raises(StateError, match=r"position targets must be within ±10000 rad"):
        sim.set_command(q)
    assert np.array_equal(sim.command.positions, ref.command.positions)
    sim.step(300)
    ref.step(300)
    assert sim.data.warning[mujoco.mjtWarning.mjWARN_BADCTRL].number == 0
    assert np.array_equal(sim.data.qpos, ref.data.qpos)


def test_efforts_are_clipped_to_the_force_range_on_request() -> None:
    """With clip_efforts the feed-forward is held at the actuator force range (±60 N·m on the
    knee); by default (the in-process API the thesis experiments use) it is held as given."""
    sim = Simulation("biped")
    knee = sim.joint_names.index("left_knee")
    assert sim.set_command([0.6], ["left_knee"], efforts=[100.0]) == ()
    assert sim.command.efforts[knee] == 100.0
    clipped = sim.set_command([0.6], ["left_knee"], efforts=[100.0], clip_efforts=True)
    assert clipped == ("left_knee feed-forward effort 100 N·m clipped to 60",)
    assert sim.command.efforts[knee] == 60.0


def _unstable_push(sim: Simulation) -> None:
    """A push within the accepted limits (10 kN, 1 m lever) that makes MuJoCo unstable
    ≈ 0.2 s later on the 0.8 kg hip roll link."""
    sim.step(50)
    sim.apply_push("left_hip_roll_link", [1e4, 0.0, 0.0], [0.0, 0.0, 1.0], 1.0)


@pytest.mark.parametrize("chunk", [1, 25])
def test_instability_raises_and_refuses_steps_until_reset(chunk: int) -> None:
    """When MuJoCo flags NaN/Inf/huge QACC (and then silently resets its data to qpos0,
    data.time back near 0), step() raises SimError naming it and the acting push, one step
    at a time and in batches; further steps are refused until reset(), which then runs
    exactly like a fresh simulation."""
    sim = Simulation("biped")
    _unstable_push(sim)
    with pytest.raises(SimError, match=r"unstable .*QACC.*left_hip_roll_link 10000 N") as info:
        for _ in range(1000 // chunk):
            sim.step(chunk)
    assert "call reset()" in str(info.value)
    assert 200 < sim.step_count < 1050
    with pytest.raises(SimError, match="call reset"):
        sim.step()
    with pytest.raises(SimError, match="call reset"):
        sim.step(5)
    sim.reset()
    ref = Simulation("biped")
    sim.step(100)
    ref.step(100)
    assert np.array_equal(sim.data.qpos, ref.data.qpos) and sim.time == ref.time


def test_bad_ctrl_written_directly_raises() -> None:
    """A huge value written straight into data.ctrl (bypassing set_command) makes MuJoCo
    ignore every control: the next step raises SimError naming CTRL and the actuator."""
    sim = Simulation("biped")
    sim.data.ctrl[3] = 1e12
    with pytest.raises(SimError, match=r"CTRL at actuator 3; MuJoCo ignored every actuator"):
        sim.step()


def test_time_ns_is_the_sim_time_in_ns() -> None:
    """time_ns(k) = round(k·Δt·1e9), also for a timestep that is not a whole number of ns."""
    sim = Simulation("biped", timestep=0.0012345678901)
    sim.step(10)
    assert sim.time_ns() == round(sim.time * 1e9) == 12345679
    assert sim.time_ns(3) == round(3 * 0.0012345678901 * 1e9)
