<!--
  14-DoF lower-body biped, after the thesis's chapter-3 robot (section 3.3: "70 cm tall,
  approx. 30 kg", 3-DoF hip, knee, 3-DoF ankle per leg). One file for MuJoCo and for
  pinocchio.buildModelFromMJCF: every body has an explicit <inertial>, all joints are hinges
  with explicit axes, no meshes, no <frame>, no inertiafromgeom. See README.md in this folder.
  Units: m, kg, kg m^2, rad, N m. Frames: x forward, y left, z up.
-->
<mujoco model="biped">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast" cone="elliptic" gravity="0 0 -9.81"/>

  <default>
    <joint type="hinge" damping="0.5" armature="0.02" frictionloss="0.05"/>
    <geom contype="0" conaffinity="2" group="1" rgba="0.6 0.6 0.7 1"/>
    <position kp="300" kv="6" ctrllimited="false"/>
    <default class="ankle">
      <joint damping="0.3" armature="0.01" frictionloss="0.03"/>
    </default>
    <default class="sole">
      <geom type="sphere" size="0.01" contype="1" conaffinity="1" group="3" condim="3"
            friction="1.0 0.005 0.0001" rgba="0.9 0.3 0.3 1"/>
    </default>
    <!-- The two legs collide with each other (bit 4: left, bit 8: right), never with their
         own side, and with the floor as before (floor contype 3 against conaffinity 2 for
         shanks and thighs, 1 for the sole spheres; the sole boxes still never touch the
         floor). The feet cannot pass through each other: a swing foot that meets the
         stance foot is stopped by it, as on a real robot. -->
    <default class="left_leg">
      <geom contype="4" conaffinity="10"/>
    </default>
    <default class="right_leg">
      <geom contype="8" conaffinity="6"/>
    </default>
    <default class="left_box">
      <geom contype="4" conaffinity="8"/>
    </default>
    <default class="right_box">
      <geom contype="8" conaffinity="4"/>
    </default>
    <default class="left_sole">
      <geom type="sphere" size="0.01" contype="5" conaffinity="9" group="3" condim="3"
            friction="1.0 0.005 0.0001" rgba="0.9 0.3 0.3 1"/>
    </default>
    <default class="right_sole">
      <geom type="sphere" size="0.01" contype="9" conaffinity="5" group="3" condim="3"
            friction="1.0 0.005 0.0001" rgba="0.9 0.3 0.3 1"/>
    </default>
  </default>

  <asset>
    <texture name="grid" type="2d" builtin="checker" width="512" height="512"
             rgb1="0.25 0.3 0.35" rgb2="0.35 0.4 0.45"/>
    <material name="grid" texture="grid" texrepeat="4 4" texuniform="true"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0 0 3" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="grid" contype="3" conaffinity="1"
          condim="3" friction="1.0 0.005 0.0001" group="0"/>

    <body name="pelvis" pos="0 0 0.52">
      <freejoint name="root"/>
      <inertial pos="0 0 0" mass="5.0" diaginertia="0.0243 0.0102 0.0262"/>
      <geom name="pelvis" type="box" size="0.06 0.11 0.05"/>
      <site name="imu" pos="0 0 0"/>

      <body name="torso" pos="0 0 0.13">
        <inertial pos="0 0 0" mass="8.6" diaginertia="0.0530 0.0324 0.0488"/>
        <geom name="torso" type="box" size="0.07 0.11 0.08"/>
        <site name="torso" pos="0 0 0"/>
      </body>

      <!-- left leg -->
      <body name="left_hip_yaw_link" pos="0 0.07 -0.05">
        <joint name="left_hip_yaw" axis="0 0 1" range="-0.6 0.6" actuatorfrcrange="-20 20"/>
        <inertial pos="0 0 -0.015" mass="0.8" diaginertia="0.0008 0.0008 0.0006"/>
        <geom type="cylinder" size="0.03 0.015" pos="0 0 -0.015"/>
        <body name="left_hip_roll_link" pos="0 0 -0.03">
          <joint name="left_hip_roll" axis="1 0 0" range="-0.35 0.6" actuatorfrcrange="-40 40"/>
          <inertial pos="0 0 0" mass="0.8" diaginertia="0.0008 0.0008 0.0008"/>
          <geom type="sphere" size="0.035"/>
          <body name="left_thigh" pos="0 0 0">
            <joint name="left_hip_pitch" axis="0 1 0" range="-1.8 0.6" actuatorfrcrange="-50 50"/>
            <inertial pos="0 0 -0.09" mass="3.0" diaginertia="0.0114 0.0114 0.0024"/>
            <geom class="left_leg" type="capsule" size="0.035" fromto="0 0 0 0 0 -0.2"/>
            <body name="left_shank" pos="0 0 -0.2">
              <joint name="left_knee" axis="0 1 0" range="0 2.3" actuatorfrcrange="-60 60"/>
              <inertial pos="0 0 -0.08" mass="2.0" diaginertia="0.0073 0.0073 0.0012"/>
              <geom class="left_leg" type="capsule" size="0.03" fromto="0 0 0 0 0 -0.2"/>
              <body name="left_ankle_yaw_link" pos="0 0 -0.17">
                <joint name="left_ankle_yaw" class="ankle" axis="0 0 1" range="-0.4 0.4"
                       actuatorfrcrange="-10 10"/>
                <inertial pos="0 0 -0.015" mass="0.3" diaginertia="0.0002 0.0002 0.0002"/>
                <body name="left_ankle_pitch_link" pos="0 0 -0.03">
                  <joint name="left_ankle_pitch" class="ankle" axis="0 1 0" range="-0.8 0.6"
                         actuatorfrcrange="-40 40"/>
                  <inertial pos="0 0 0" mass="0.3" diaginertia="0.0002 0.0002 0.0002"/>
                  <geom type="cylinder" size="0.02 0.03" zaxis="0 1 0"/>
                  <body name="left_foot" pos="0 0 0">
                    <joint name="left_ankle_roll" class="ankle" axis="1 0 0" range="-0.4 0.4"
                           actuatorfrcrange="-25 25"/>
                    <inertial pos="0.02 0 -0.03" mass="1.0" diaginertia="0.00097 0.00283 0.00353"/>
                    <geom name="left_sole_box" class="left_box" type="box" size="0.09 0.05 0.015" pos="0.02 0 -0.035"/>
                    <geom name="left_sole_fl" class="left_sole" pos="0.11 0.05 -0.04"/>
                    <geom name="left_sole_fr" class="left_sole" pos="0.11 -0.05 -0.04"/>
                    <geom name="left_sole_bl" class="left_sole" pos="-0.07 0.05 -0.04"/>
                    <geom name="left_sole_br" class="left_sole" pos="-0.07 -0.05 -0.04"/>
                    <site name="left_sole" pos="0.02 0 -0.05" size="0.01"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <!-- right leg: mirror of the left about the x-z plane -->
      <body name="right_hip_yaw_link" pos="0 -0.07 -0.05">
        <joint name="right_hip_yaw" axis="0 0 1" range="-0.6 0.6" actuatorfrcrange="-20 20"/>
        <inertial pos="0 0 -0.015" mass="0.8" diaginertia="0.0008 0.0008 0.0006"/>
        <geom type="cylinder" size="0.03 0.015" pos="0 0 -0.015"/>
        <body name="right_hip_roll_link" pos="0 0 -0.03">
          <joint name="right_hip_roll" axis="1 0 0" range="-0.6 0.35" actuatorfrcrange="-40 40"/>
          <inertial pos="0 0 0" mass="0.8" diaginertia="0.0008 0.0008 0.0008"/>
          <geom type="sphere" size="0.035"/>
          <body name="right_thigh" pos="0 0 0">
            <joint name="right_hip_pitch" axis="0 1 0" range="-1.8 0.6" actuatorfrcrange="-50 50"/>
            <inertial pos="0 0 -0.09" mass="3.0" diaginertia="0.0114 0.0114 0.0024"/>
            <geom class="right_leg" type="capsule" size="0.035" fromto="0 0 0 0 0 -0.2"/>
            <body name="right_shank" pos="0 0 -0.2">
              <joint name="right_knee" axis="0 1 0" range="0 2.3" actuatorfrcrange="-60 60"/>
              <inertial pos="0 0 -0.08" mass="2.0" diaginertia="0.0073 0.0073 0.0012"/>
              <geom class="right_leg" type="capsule" size="0.03" fromto="0 0 0 0 0 -0.2"/>
              <body name="right_ankle_yaw_link" pos="0 0 -0.17">
                <joint name="right_ankle_yaw" class="ankle" axis="0 0 1" range="-0.4 0.4"
                       actuatorfrcrange="-10 10"/>
                <inertial pos="0 0 -0.015" mass="0.3" diaginertia="0.0002 0.0002 0.0002"/>
                <body name="right_ankle_pitch_link" pos="0 0 -0.03">
                  <joint name="right_ankle_pitch" class="ankle" axis="0 1 0" range="-0.8 0.6"
                         actuatorfrcrange="-40 40"/>
                  <inertial pos="0 0 0" mass="0.3" diaginertia="0.0002 0.0002 0.0002"/>
                  <geom type="cylinder" size="0.02 0.03" zaxis="0 1 0"/>
                  <body name="right_foot" pos="0 0 0">
                    <joint name="right_ankle_roll" class="ankle" axis="1 0 0" range="-0.4 0.4"
                           actuatorfrcrange="-25 25"/>
                    <inertial pos="0.02 0 -0.03" mass="1.0" diaginertia="0.00097 0.00283 0.00353"/>
                    <geom name="right_sole_box" class="right_box" type="box" size="0.09 0.05 0.015" pos="0.02 0 -0.035"/>
                    <geom name="right_sole_fl" class="right_sole" pos="0.11 0.05 -0.04"/>
                    <geom name="right_sole_fr" class="right_sole" pos="0.11 -0.05 -0.04"/>
                    <geom name="right_sole_bl" class="right_sole" pos="-0.07 0.05 -0.04"/>
                    <geom name="right_sole_br" class="right_sole" pos="-0.07 -0.05 -0.04"/>
                    <site name="right_sole" pos="0.02 0 -0.05" size="0.01"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="left_hip_yaw" joint="left_hip_yaw" forcerange="-20 20"/>
    <position name="left_hip_roll" joint="left_hip_roll" forcerange="-40 40"/>
    <position name="left_hip_pitch" joint="left_hip_pitch" forcerange="-50 50"/>
    <position name="left_knee" joint="left_knee" forcerange="-60 60"/>
    <position name="left_ankle_yaw" joint="left_ankle_yaw" forcerange="-10 10"/>
    <position name="left_ankle_pitch" joint="left_ankle_pitch" forcerange="-40 40"/>
    <position name="left_ankle_roll" joint="left_ankle_roll" forcerange="-25 25"/>
    <position name="right_hip_yaw" joint="right_hip_yaw" forcerange="-20 20"/>
    <position name="right_hip_roll" joint="right_hip_roll" forcerange="-40 40"/>
    <position name="right_hip_pitch" joint="right_hip_pitch" forcerange="-50 50"/>
    <position name="right_knee" joint="right_knee" forcerange="-60 60"/>
    <position name="right_ankle_yaw" joint="right_ankle_yaw" forcerange="-10 10"/>
    <position name="right_ankle_pitch" joint="right_ankle_pitch" forcerange="-40 40"/>
    <position name="right_ankle_roll" joint="right_ankle_roll" forcerange="-25 25"/>
  </actuator>

  <!-- KEYFRAMES (generated by sim_bridge/keyframes.py; do not edit by hand) -->
  <keyframe>
    <key name="standing"
         qpos="-0.004675913 0 0.521715788 0.999882183 0 0.015349954 0 0 0 -0.193405324 0.391011651 0 -0.228307441 0 0 0 -0.193405324 0.391011651 0 -0.228307441 0"
         ctrl="0 0 -0.193405324 0.391011651 0 -0.228307441 0 0 0 -0.193405324 0.391011651 0 -0.228307441 0"/>
    <key name="staggered"
         qpos="-0.00454146 0.00076245 0.51458389 0.999145644 0.012255845 0.019721784 -0.034188121 0.035027759 -0.026063641 -0.40367439 0.406193118 0.032865693 -0.041968451 0.000124765 0.03570847 -0.039672032 0.002000676 0.365406202 0.034431771 -0.407078778 0.001444853"
         ctrl="0.035027759 -0.026063641 -0.40367439 0.406193118 0.032865693 -0.041968451 0.000124765 0.03570847 -0.039672032 0.002000676 0.365406202 0.034431771 -0.407078778 0.001444853"/>
  </keyframe>
</mujoco>
