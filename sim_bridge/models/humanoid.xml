<!--
  27-DoF humanoid (about 1.5 m, 61.3 kg): legs as the biped (3-DoF hip, knee, 3-DoF ankle),
  3-DoF waist, 2-DoF neck, 4-DoF arms (shoulder pitch/roll/yaw, elbow). One file for MuJoCo
  and pinocchio.buildModelFromMJCF: explicit <inertial> everywhere, hinge joints only, no
  meshes, no <frame>, no inertiafromgeom. See README.md in this folder.
  Units: m, kg, kg m^2, rad, N m. Frames: x forward, y left, z up.
-->
<mujoco model="humanoid">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast" cone="elliptic" gravity="0 0 -9.81"/>

  <default>
    <joint type="hinge" damping="1.0" armature="0.05" frictionloss="0.1"/>
    <geom contype="0" conaffinity="2" group="1" rgba="0.6 0.6 0.7 1"/>
    <position kp="1500" kv="30" ctrllimited="false"/>
    <default class="ankle">
      <joint damping="0.5" armature="0.03" frictionloss="0.05"/>
    </default>
    <default class="arm">
      <joint damping="0.3" armature="0.02" frictionloss="0.05"/>
      <position kp="200" kv="4"/>
    </default>
    <default class="neck">
      <joint damping="0.1" armature="0.005" frictionloss="0.02"/>
      <position kp="50" kv="1"/>
    </default>
    <default class="sole">
      <geom type="sphere" size="0.01" contype="1" conaffinity="1" group="3" condim="3"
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

    <body name="pelvis" pos="0 0 0.9">
      <freejoint name="root"/>
      <inertial pos="0 0 0" mass="7.0" diaginertia="0.05413 0.02333 0.06067"/>
      <geom name="pelvis" type="box" size="0.08 0.14 0.06"/>
      <site name="imu" pos="0 0 0"/>

      <!-- left leg -->
      <body name="left_hip_yaw_link" pos="0 0.1 -0.06">
        <joint name="left_hip_yaw" axis="0 0 1" range="-0.7 0.7" actuatorfrcrange="-60 60"/>
        <inertial pos="0 0 -0.02" mass="1.2" diaginertia="0.0015 0.0015 0.0012"/>
        <geom type="cylinder" size="0.045 0.02" pos="0 0 -0.02"/>
        <body name="left_hip_roll_link" pos="0 0 -0.04">
          <joint name="left_hip_roll" axis="1 0 0" range="-0.4 0.7" actuatorfrcrange="-120 120"/>
          <inertial pos="0 0 0" mass="1.2" diaginertia="0.0016 0.0016 0.0016"/>
          <geom type="sphere" size="0.05"/>
          <body name="left_thigh" pos="0 0 0">
            <joint name="left_hip_pitch" axis="0 1 0" range="-2.0 0.7" actuatorfrcrange="-150 150"/>
            <inertial pos="0 0 -0.15" mass="6.0" diaginertia="0.0702 0.0702 0.0108"/>
            <geom type="capsule" size="0.06" fromto="0 0 0 0 0 -0.36"/>
            <body name="left_shank" pos="0 0 -0.36">
              <joint name="left_knee" axis="0 1 0" range="0 2.4" actuatorfrcrange="-200 200"/>
              <inertial pos="0 0 -0.15" mass="3.5" diaginertia="0.03957 0.03957 0.00354"/>
              <geom type="capsule" size="0.045" fromto="0 0 0 0 0 -0.36"/>
              <body name="left_ankle_yaw_link" pos="0 0 -0.32">
                <joint name="left_ankle_yaw" class="ankle" axis="0 0 1" range="-0.5 0.5"
                       actuatorfrcrange="-30 30"/>
                <inertial pos="0 0 -0.02" mass="0.5" diaginertia="0.0004 0.0004 0.0004"/>
                <body name="left_ankle_pitch_link" pos="0 0 -0.04">
                  <joint name="left_ankle_pitch" class="ankle" axis="0 1 0" range="-0.9 0.7"
                         actuatorfrcrange="-120 120"/>
                  <inertial pos="0 0 0" mass="0.5" diaginertia="0.0004 0.0004 0.0004"/>
                  <geom type="cylinder" size="0.03 0.04" zaxis="0 1 0"/>
                  <body name="left_foot" pos="0 0 0">
                    <joint name="left_ankle_roll" class="ankle" axis="1 0 0" range="-0.5 0.5"
                           actuatorfrcrange="-60 60"/>
                    <inertial pos="0.03 0 -0.045" mass="1.2" diaginertia="0.00146 0.00509 0.00605"/>
                    <geom name="left_sole_box" conaffinity="0" type="box" size="0.11 0.055 0.02" pos="0.03 0 -0.05"/>
                    <geom name="left_sole_fl" class="sole" pos="0.14 0.055 -0.06"/>
                    <geom name="left_sole_fr" class="sole" pos="0.14 -0.055 -0.06"/>
                    <geom name="left_sole_bl" class="sole" pos="-0.08 0.055 -0.06"/>
                    <geom name="left_sole_br" class="sole" pos="-0.08 -0.055 -0.06"/>
                    <site name="left_sole" pos="0.03 0 -0.07" size="0.01"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <!-- right leg -->
      <body name="right_hip_yaw_link" pos="0 -0.1 -0.06">
        <joint name="right_hip_yaw" axis="0 0 1" range="-0.7 0.7" actuatorfrcrange="-60 60"/>
        <inertial pos="0 0 -0.02" mass="1.2" diaginertia="0.0015 0.0015 0.0012"/>
        <geom type="cylinder" size="0.045 0.02" pos="0 0 -0.02"/>
        <body name="right_hip_roll_link" pos="0 0 -0.04">
          <joint name="right_hip_roll" axis="1 0 0" range="-0.7 0.4" actuatorfrcrange="-120 120"/>
          <inertial pos="0 0 0" mass="1.2" diaginertia="0.0016 0.0016 0.0016"/>
          <geom type="sphere" size="0.05"/>
          <body name="right_thigh" pos="0 0 0">
            <joint name="right_hip_pitch" axis="0 1 0" range="-2.0 0.7" actuatorfrcrange="-150 150"/>
            <inertial pos="0 0 -0.15" mass="6.0" diaginertia="0.0702 0.0702 0.0108"/>
            <geom type="capsule" size="0.06" fromto="0 0 0 0 0 -0.36"/>
            <body name="right_shank" pos="0 0 -0.36">
              <joint name="right_knee" axis="0 1 0" range="0 2.4" actuatorfrcrange="-200 200"/>
              <inertial pos="0 0 -0.15" mass="3.5" diaginertia="0.03957 0.03957 0.00354"/>
              <geom type="capsule" size="0.045" fromto="0 0 0 0 0 -0.36"/>
              <body name="right_ankle_yaw_link" pos="0 0 -0.32">
                <joint name="right_ankle_yaw" class="ankle" axis="0 0 1" range="-0.5 0.5"
                       actuatorfrcrange="-30 30"/>
                <inertial pos="0 0 -0.02" mass="0.5" diaginertia="0.0004 0.0004 0.0004"/>
                <body name="right_ankle_pitch_link" pos="0 0 -0.04">
                  <joint name="right_ankle_pitch" class="ankle" axis="0 1 0" range="-0.9 0.7"
                         actuatorfrcrange="-120 120"/>
                  <inertial pos="0 0 0" mass="0.5" diaginertia="0.0004 0.0004 0.0004"/>
                  <geom type="cylinder" size="0.03 0.04" zaxis="0 1 0"/>
                  <body name="right_foot" pos="0 0 0">
                    <joint name="right_ankle_roll" class="ankle" axis="1 0 0" range="-0.5 0.5"
                           actuatorfrcrange="-60 60"/>
                    <inertial pos="0.03 0 -0.045" mass="1.2" diaginertia="0.00146 0.00509 0.00605"/>
                    <geom name="right_sole_box" conaffinity="0" type="box" size="0.11 0.055 0.02" pos="0.03 0 -0.05"/>
                    <geom name="right_sole_fl" class="sole" pos="0.14 0.055 -0.06"/>
                    <geom name="right_sole_fr" class="sole" pos="0.14 -0.055 -0.06"/>
                    <geom name="right_sole_bl" class="sole" pos="-0.08 0.055 -0.06"/>
                    <geom name="right_sole_br" class="sole" pos="-0.08 -0.055 -0.06"/>
                    <site name="right_sole" pos="0.03 0 -0.07" size="0.01"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <body name="waist_yaw_link" pos="0 0 0.08">
        <joint name="waist_yaw" axis="0 0 1" range="-1.0 1.0" actuatorfrcrange="-60 60"/>
        <inertial pos="0 0 0" mass="1.0" diaginertia="0.0015 0.00113 0.00203"/>
        <geom type="cylinder" size="0.06 0.02"/>
        <body name="waist_roll_link" pos="0 0 0">
          <joint name="waist_roll" axis="1 0 0" range="-0.4 0.4" actuatorfrcrange="-100 100"/>
          <inertial pos="0 0 0" mass="0.5" diaginertia="0.0004 0.0004 0.0004"/>
          <body name="torso" pos="0 0 0.2">
            <joint name="waist_pitch" axis="0 1 0" range="-0.5 1.0" actuatorfrcrange="-120 120"
                   pos="0 0 -0.2"/>
            <inertial pos="0 0 0" mass="12.0" diaginertia="0.232 0.1696 0.1424"/>
            <geom name="torso" type="box" size="0.1 0.16 0.18"/>
            <site name="torso" pos="0 0 0"/>
            <body name="neck_yaw_link" pos="0 0 0.19">
              <joint name="neck_yaw" class="neck" axis="0 0 1" range="-1.2 1.2"
                     actuatorfrcrange="-10 10"/>
              <inertial pos="0 0 0.02" mass="0.3" diaginertia="0.0002 0.0002 0.0002"/>
              <geom type="cylinder" size="0.03 0.025" pos="0 0 0.02"/>
              <body name="head" pos="0 0 0.05">
                <joint name="neck_pitch" class="neck" axis="0 1 0" range="-0.6 0.8"
                       actuatorfrcrange="-10 10"/>
                <inertial pos="0 0 0.08" mass="3.5" diaginertia="0.01134 0.01134 0.01134"/>
                <geom name="head" type="sphere" size="0.09" pos="0 0 0.08"/>
              </body>
            </body>

          <!-- left arm -->
          <body name="left_shoulder_pitch_link" pos="0 0.2 0.13">
            <joint name="left_shoulder_pitch" class="arm" axis="0 1 0" range="-2.8 1.2"
                   actuatorfrcrange="-40 40"/>
            <inertial pos="0 0 0" mass="0.6" diaginertia="0.0006 0.0006 0.0006"/>
            <geom type="sphere" size="0.045"/>
            <body name="left_shoulder_roll_link" pos="0 0 0">
              <joint name="left_shoulder_roll" class="arm" axis="1 0 0" range="-0.3 2.5"
                     actuatorfrcrange="-40 40"/>
              <inertial pos="0 0 -0.02" mass="0.6" diaginertia="0.0006 0.0006 0.0006"/>
              <body name="left_upper_arm" pos="0 0 -0.04">
                <joint name="left_shoulder_yaw" class="arm" axis="0 0 1" range="-1.5 1.5"
                       actuatorfrcrange="-20 20"/>
                <inertial pos="0 0 -0.1" mass="1.8" diaginertia="0.01086 0.01086 0.00144"/>
                <geom type="capsule" size="0.04" fromto="0 0 0 0 0 -0.22"/>
                <body name="left_forearm" pos="0 0 -0.22">
                  <joint name="left_elbow" class="arm" axis="0 1 0" range="-2.4 0"
                         actuatorfrcrange="-30 30"/>
                  <inertial pos="0 0 -0.11" mass="1.4" diaginertia="0.00832 0.00832 0.00086"/>
                  <geom type="capsule" size="0.035" fromto="0 0 0 0 0 -0.24"/>
                  <site name="left_hand" pos="0 0 -0.26"/>
                </body>
              </body>
            </body>
          </body>

          <!-- right arm -->
          <body name="right_shoulder_pitch_link" pos="0 -0.2 0.13">
            <joint name="right_shoulder_pitch" class="arm" axis="0 1 0" range="-2.8 1.2"
                   actuatorfrcrange="-40 40"/>
            <inertial pos="0 0 0" mass="0.6" diaginertia="0.0006 0.0006 0.0006"/>
            <geom type="sphere" size="0.045"/>
            <body name="right_shoulder_roll_link" pos="0 0 0">
              <joint name="right_shoulder_roll" class="arm" axis="1 0 0" range="-2.5 0.3"
                     actuatorfrcrange="-40 40"/>
              <inertial pos="0 0 -0.02" mass="0.6" diaginertia="0.0006 0.0006 0.0006"/>
              <body name="right_upper_arm" pos="0 0 -0.04">
                <joint name="right_shoulder_yaw" class="arm" axis="0 0 1" range="-1.5 1.5"
                       actuatorfrcrange="-20 20"/>
                <inertial pos="0 0 -0.1" mass="1.8" diaginertia="0.01086 0.01086 0.00144"/>
                <geom type="capsule" size="0.04" fromto="0 0 0 0 0 -0.22"/>
                <body name="right_forearm" pos="0 0 -0.22">
                  <joint name="right_elbow" class="arm" axis="0 1 0" range="-2.4 0"
                         actuatorfrcrange="-30 30"/>
                  <inertial pos="0 0 -0.11" mass="1.4" diaginertia="0.00832 0.00832 0.00086"/>
                  <geom type="capsule" size="0.035" fromto="0 0 0 0 0 -0.24"/>
                  <site name="right_hand" pos="0 0 -0.26"/>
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
    <position name="left_hip_yaw" joint="left_hip_yaw" forcerange="-60 60"/>
    <position name="left_hip_roll" joint="left_hip_roll" forcerange="-120 120"/>
    <position name="left_hip_pitch" joint="left_hip_pitch" forcerange="-150 150"/>
    <position name="left_knee" joint="left_knee" forcerange="-200 200"/>
    <position name="left_ankle_yaw" joint="left_ankle_yaw" forcerange="-30 30"/>
    <position name="left_ankle_pitch" joint="left_ankle_pitch" forcerange="-120 120"/>
    <position name="left_ankle_roll" joint="left_ankle_roll" forcerange="-60 60"/>
    <position name="right_hip_yaw" joint="right_hip_yaw" forcerange="-60 60"/>
    <position name="right_hip_roll" joint="right_hip_roll" forcerange="-120 120"/>
    <position name="right_hip_pitch" joint="right_hip_pitch" forcerange="-150 150"/>
    <position name="right_knee" joint="right_knee" forcerange="-200 200"/>
    <position name="right_ankle_yaw" joint="right_ankle_yaw" forcerange="-30 30"/>
    <position name="right_ankle_pitch" joint="right_ankle_pitch" forcerange="-120 120"/>
    <position name="right_ankle_roll" joint="right_ankle_roll" forcerange="-60 60"/>
    <position name="waist_yaw" joint="waist_yaw" forcerange="-60 60"/>
    <position name="waist_roll" joint="waist_roll" forcerange="-100 100"/>
    <position name="waist_pitch" joint="waist_pitch" forcerange="-120 120"/>
    <position name="neck_yaw" class="neck" joint="neck_yaw" forcerange="-10 10"/>
    <position name="neck_pitch" class="neck" joint="neck_pitch" forcerange="-10 10"/>
    <position name="left_shoulder_pitch" class="arm" joint="left_shoulder_pitch" forcerange="-40 40"/>
    <position name="left_shoulder_roll" class="arm" joint="left_shoulder_roll" forcerange="-40 40"/>
    <position name="left_shoulder_yaw" class="arm" joint="left_shoulder_yaw" forcerange="-20 20"/>
    <position name="left_elbow" class="arm" joint="left_elbow" forcerange="-30 30"/>
    <position name="right_shoulder_pitch" class="arm" joint="right_shoulder_pitch" forcerange="-40 40"/>
    <position name="right_shoulder_roll" class="arm" joint="right_shoulder_roll" forcerange="-40 40"/>
    <position name="right_shoulder_yaw" class="arm" joint="right_shoulder_yaw" forcerange="-20 20"/>
    <position name="right_elbow" class="arm" joint="right_elbow" forcerange="-30 30"/>
  </actuator>

  <!-- KEYFRAMES (generated by sim_bridge/keyframes.py; do not edit by hand) -->
  <keyframe>
    <key name="standing"
         qpos="-0.012645348 0 0.875391281 0.99994381 0 0.010600792 0 0 0 -0.196413382 0.393577358 0 -0.218365957 0 0 0 -0.196413382 0.393577358 0 -0.218365957 0 0 0 0.007180746 0 0.000352016 -0.000965135 0.150003994 2.35e-07 -0.30018651 -0.000965135 -0.150003994 -2.35e-07 -0.30018651"
         ctrl="0 0 -0.196413382 0.393577358 0 -0.218365957 0 0 0 -0.196413382 0.393577358 0 -0.218365957 0 0 0 0.007180746 0 0.000352016 -0.000965135 0.150003994 2.35e-07 -0.30018651 -0.000965135 -0.150003994 -2.35e-07 -0.30018651"/>
    <key name="single_support_left"
         qpos="-0.026018418 0.105472938 0.876926699 0.99836898 -0.048720358 0.025102617 -0.015986395 0.002621604 -0.03754982 -0.254920318 0.409450783 0.0254452 -0.2071589 0.130426143 -0.01404105 -0.050793353 -0.522081928 0.923539777 0.045443739 -0.454943306 0.129799836 0.000969303 -0.060686795 0.01377694 2.034e-06 0.000683293 -0.00195609 0.158360897 0.000491437 -0.300367579 -0.001960762 -0.142049262 0.000467547 -0.300512682"
         ctrl="0.002621604 -0.03754982 -0.254920318 0.409450783 0.0254452 -0.2071589 0.130426143 -0.01404105 -0.050793353 -0.522081928 0.923539777 0.045443739 -0.454943306 0.129799836 0.000969303 -0.060686795 0.01377694 2.034e-06 0.000683293 -0.00195609 0.158360897 0.000491437 -0.300367579 -0.001960762 -0.142049262 0.000467547 -0.300512682"/>
  </keyframe>
</mujoco>
