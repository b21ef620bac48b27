<!--
  qpforce Model II (Hyon & Cheng 2006, Sec. V-A, Fig. 1(c)): Model I's base and 7-DOF legs, a
  3-DOF trunk (waist yaw/roll/pitch) and two 7-DOF arms (shoulder pitch/roll/yaw, elbow, wrist
  yaw/pitch/roll); 31 joints, 75 kg as Model I (the paper gives no Model II masses): pelvis
  7.5 kg, legs 14.2 kg each, trunk 29.1 kg (28.1 kg torso with its CoM 0.40 m above the waist,
  inertia Model I's scaled by mass), arms 5.0 kg each (upper arm 0.28 m 1.8 kg, forearm 0.25 m
  1.4 kg, hand 0.6 kg, four 0.3 kg joint links). Shoulders 0.55 m above the waist, 0.22 m to
  the side. Each hand has a 6 x 6 cm flat "knuckle" face at its end with contact spheres and
  sites at its 4 corners (group left_hand / right_hand), for resting on a table.
  Contact, solver and actuator conventions as Model I (model1.xml).
-->
<mujoco model="qpforce_model2">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast" cone="pyramidal"/>
  <size memory="4M"/>
  <default>
    <joint type="hinge" limited="true" armature="0.01" damping="0"/>
    <default class="leg"/>
    <default class="waist"/>
    <default class="arm"/>
    <default class="body">
      <geom contype="2" conaffinity="1" rgba="0.6 0.65 0.75 1" mass="0"/>
    </default>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="1" rgba="0.3 0.3 0.35 1" mass="0"/>
    </default>
    <default class="corner">
      <geom type="sphere" size="0.005" contype="2" conaffinity="1" condim="3" friction="1.0 0.005 0.0001" solref="0.004 1" mass="0" rgba="0.9 0.3 0.2 1"/>
    </default>
    <motor ctrllimited="true"/>
  </default>
  <visual>
    <global offwidth="1280" offheight="720"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.82 0.84 0.86" rgb2="0.72 0.74 0.76" width="512" height="512"/>
    <material name="grid" texture="grid" texrepeat="8 8" reflectance="0.05"/>
  </asset>
  <worldbody>
    <light name="sun" pos="0 -2 4" dir="0 0.4 -1" directional="true"/>
    <geom name="floor" type="plane" size="20 20 0.1" material="grid" contype="1" conaffinity="1" friction="1.0 0.005 0.0001" solref="0.004 1"/>
    <body name="pelvis" pos="0 0 0.70">
      <freejoint name="root"/>
      <inertial pos="0 0 0.03" mass="7.5" diaginertia="0.048 0.034 0.064"/>
      <geom name="pelvis_geom" type="box" pos="0 0 0.03" size="0.09 0.12 0.06" class="body"/>
      <site name="pelvis_imu" pos="0 0 0" size="0.01"/>
      <body name="waist_yaw_link" pos="0 0 0.10">
        <joint name="waist_yaw" axis="0 0 1" range="-1.0 1.0" class="waist"/>
        <inertial pos="0 0 0.02" mass="0.5" diaginertia="0.001 0.001 0.001"/>
        <body name="waist_roll_link">
          <joint name="waist_roll" axis="1 0 0" range="-0.6 0.6" class="waist"/>
          <inertial pos="0 0 0.02" mass="0.5" diaginertia="0.001 0.001 0.001"/>
          <body name="torso">
            <joint name="waist_pitch" axis="0 1 0" range="-0.6 1.0" class="waist"/>
            <inertial pos="0 0 0.40" mass="28.1" diaginertia="1.451 1.260 0.417"/>
            <geom name="torso_geom" type="box" pos="0 0 0.40" size="0.11 0.16 0.28" class="body"/>
            <geom name="head_geom" type="sphere" pos="0 0 0.80" size="0.10" class="body"/>
            <site name="torso_imu" pos="0 0 0.30" size="0.01"/>
            <body name="l_shoulder_pitch_link" pos="0 0.220 0.55">
              <joint name="l_shoulder_pitch" axis="0 1 0" range="-3.0 1.5" class="arm"/>
              <inertial pos="0 0 0" mass="0.3" diaginertia="0.0005 0.0005 0.0005"/>
              <body name="l_shoulder_roll_link">
                <joint name="l_shoulder_roll" axis="1 0 0" range="-0.3 2.8" class="arm"/>
                <inertial pos="0 0 0" mass="0.3" diaginertia="0.0005 0.0005 0.0005"/>
                <body name="l_upper_arm">
                  <joint name="l_shoulder_yaw" axis="0 0 1" range="-2.0 2.0" class="arm"/>
                  <inertial pos="0 0 -0.13" mass="1.8" diaginertia="0.0125 0.0125 0.0016"/>
                  <geom name="l_upper_arm_geom" type="capsule" fromto="0 0 -0.03 0 0 -0.25" size="0.04" class="body"/>
                  <body name="l_forearm" pos="0 0 -0.28">
                    <joint name="l_elbow" axis="0 1 0" range="-2.4 0.0" class="arm"/>
                    <inertial pos="0 0 -0.11" mass="1.4" diaginertia="0.0075 0.0075 0.0009"/>
                    <geom name="l_forearm_geom" type="capsule" fromto="0 0 -0.03 0 0 -0.22" size="0.035" class="body"/>
                    <body name="l_wrist_yaw_link" pos="0 0 -0.25">
                      <joint name="l_wrist_yaw" axis="0 0 1" range="-1.5 1.5" class="arm"/>
                      <inertial pos="0 0 0" mass="0.3" diaginertia="0.0003 0.0003 0.0003"/>
                      <body name="l_wrist_pitch_link">
                        <joint name="l_wrist_pitch" axis="0 1 0" range="-1.5 1.5" class="arm"/>
                        <inertial pos="0 0 0" mass="0.3" diaginertia="0.0003 0.0003 0.0003"/>
                      <body name="l_hand">
                        <joint name="l_wrist_roll" axis="1 0 0" range="-1.0 1.0" class="arm"/>
                        <inertial pos="0 0 -0.045" mass="0.6" diaginertia="0.0008 0.0008 0.0004"/>
                        <geom name="l_hand_geom" type="box" pos="0 0 -0.04" size="0.035 0.035 0.03" class="visual"/>
                        <geom name="l_hand_fo_geom" class="corner" pos="0.030 0.030 -0.075"/>
                        <site name="l_hand_fo" pos="0.030 0.030 -0.080" size="0.004"/>
                        <geom name="l_hand_fi_geom" class="corner" pos="0.030 -0.030 -0.075"/>
                        <site name="l_hand_fi" pos="0.030 -0.030 -0.080" size="0.004"/>
                        <geom name="l_hand_bi_geom" class="corner" pos="-0.030 -0.030 -0.075"/>
                        <site name="l_hand_bi" pos="-0.030 -0.030 -0.080" size="0.004"/>
                        <geom name="l_hand_bo_geom" class="corner" pos="-0.030 0.030 -0.075"/>
                        <site name="l_hand_bo" pos="-0.030 0.030 -0.080" size="0.004"/>
                      </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
            <body name="r_shoulder_pitch_link" pos="0 -0.220 0.55">
              <joint name="r_shoulder_pitch" axis="0 1 0" range="-3.0 1.5" class="arm"/>
              <inertial pos="0 0 0" mass="0.3" diaginertia="0.0005 0.0005 0.0005"/>
              <body name="r_shoulder_roll_link">
                <joint name="r_shoulder_roll" axis="1 0 0" range="-2.8 0.3" class="arm"/>
                <inertial pos="0 0 0" mass="0.3" diaginertia="0.0005 0.0005 0.0005"/>
                <body name="r_upper_arm">
                  <joint name="r_shoulder_yaw" axis="0 0 1" range="-2.0 2.0" class="arm"/>
                  <inertial pos="0 0 -0.13" mass="1.8" diaginertia="0.0125 0.0125 0.0016"/>
                  <geom name="r_upper_arm_geom" type="capsule" fromto="0 0 -0.03 0 0 -0.25" size="0.04" class="body"/>
                  <body name="r_forearm" pos="0 0 -0.28">
                    <joint name="r_elbow" axis="0 1 0" range="-2.4 0.0" class="arm"/>
                    <inertial pos="0 0 -0.11" mass="1.4" diaginertia="0.0075 0.0075 0.0009"/>
                    <geom name="r_forearm_geom" type="capsule" fromto="0 0 -0.03 0 0 -0.22" size="0.035" class="body"/>
                    <body name="r_wrist_yaw_link" pos="0 0 -0.25">
                      <joint name="r_wrist_yaw" axis="0 0 1" range="-1.5 1.5" class="arm"/>
                      <inertial pos="0 0 0" mass="0.3" diaginertia="0.0003 0.0003 0.0003"/>
                      <body name="r_wrist_pitch_link">
                        <joint name="r_wrist_pitch" axis="0 1 0" range="-1.5 1.5" class="arm"/>
                        <inertial pos="0 0 0" mass="0.3" diaginertia="0.0003 0.0003 0.0003"/>
                      <body name="r_hand">
                        <joint name="r_wrist_roll" axis="1 0 0" range="-1.0 1.0" class="arm"/>
                        <inertial pos="0 0 -0.045" mass="0.6" diaginertia="0.0008 0.0008 0.0004"/>
                        <geom name="r_hand_geom" type="box" pos="0 0 -0.04" size="0.035 0.035 0.03" class="visual"/>
                        <geom name="r_hand_fo_geom" class="corner" pos="0.030 -0.030 -0.075"/>
                        <site name="r_hand_fo" pos="0.030 -0.030 -0.080" size="0.004"/>
                        <geom name="r_hand_fi_geom" class="corner" pos="0.030 0.030 -0.075"/>
                        <site name="r_hand_fi" pos="0.030 0.030 -0.080" size="0.004"/>
                        <geom name="r_hand_bi_geom" class="corner" pos="-0.030 0.030 -0.075"/>
                        <site name="r_hand_bi" pos="-0.030 0.030 -0.080" size="0.004"/>
                        <geom name="r_hand_bo_geom" class="corner" pos="-0.030 -0.030 -0.075"/>
                        <site name="r_hand_bo" pos="-0.030 -0.030 -0.080" size="0.004"/>
                      </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <body name="l_hip_yaw_link" pos="0 0.055 0">
        <joint name="l_hip_yaw" axis="0 0 1" range="-0.8 0.8" class="leg"/>
        <inertial pos="0 0 -0.02" mass="0.5" diaginertia="0.001 0.001 0.001"/>
        <body name="l_hip_roll_link">
          <joint name="l_hip_roll" axis="1 0 0" range="-0.6 0.6" class="leg"/>
          <inertial pos="0 0 -0.02" mass="0.5" diaginertia="0.001 0.001 0.001"/>
          <body name="l_thigh">
            <joint name="l_hip_pitch" axis="0 1 0" range="-2.0 0.8" class="leg"/>
            <inertial pos="0 0 -0.14" mass="6.0" diaginertia="0.0566 0.0566 0.0108"/>
            <geom name="l_thigh_geom" type="capsule" fromto="0 0 -0.02 0 0 -0.30" size="0.055" class="body"/>
            <body name="l_shank" pos="0 0 -0.32">
              <joint name="l_knee" axis="0 1 0" range="0.0 2.6" class="leg"/>
              <inertial pos="0 0 -0.14" mass="4.2" diaginertia="0.0385 0.0385 0.00525"/>
              <geom name="l_shank_geom" type="capsule" fromto="0 0 -0.03 0 0 -0.27" size="0.045" class="body"/>
              <body name="l_ankle_yaw_link" pos="0 0 -0.32">
                <joint name="l_ankle_yaw" axis="0 0 1" range="-0.8 0.8" class="leg"/>
                <inertial pos="0 0 0.02" mass="0.5" diaginertia="0.001 0.001 0.001"/>
                <body name="l_ankle_pitch_link">
                  <joint name="l_ankle_pitch" axis="0 1 0" range="-1.2 1.0" class="leg"/>
                  <inertial pos="0 0 0" mass="0.5" diaginertia="0.001 0.001 0.001"/>
                  <body name="l_foot">
                    <joint name="l_ankle_roll" axis="1 0 0" range="-0.6 0.6" class="leg"/>
                    <inertial pos="0.025 0 -0.045" mass="2.0" diaginertia="0.0018 0.0039 0.0054"/>
                    <geom name="l_sole_geom" type="box" pos="0.025 0 -0.045" size="0.075 0.05 0.015" class="visual"/>
              <geom name="l_sole_fo_geom" class="corner" pos="0.100 0.050 -0.055"/>
              <geom name="l_sole_fi_geom" class="corner" pos="0.100 -0.050 -0.055"/>
              <geom name="l_sole_bi_geom" class="corner" pos="-0.050 -0.050 -0.055"/>
              <geom name="l_sole_bo_geom" class="corner" pos="-0.050 0.050 -0.055"/>
              <site name="l_sole_fo" pos="0.100 0.050 -0.060" size="0.004"/>
              <site name="l_sole_fi" pos="0.100 -0.050 -0.060" size="0.004"/>
              <site name="l_sole_bi" pos="-0.050 -0.050 -0.060" size="0.004"/>
              <site name="l_sole_bo" pos="-0.050 0.050 -0.060" size="0.004"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <body name="r_hip_yaw_link" pos="0 -0.055 0">
        <joint name="r_hip_yaw" axis="0 0 1" range="-0.8 0.8" class="leg"/>
        <inertial pos="0 0 -0.02" mass="0.5" diaginertia="0.001 0.001 0.001"/>
        <body name="r_hip_roll_link">
          <joint name="r_hip_roll" axis="1 0 0" range="-0.6 0.6" class="leg"/>
          <inertial pos="0 0 -0.02" mass="0.5" diaginertia="0.001 0.001 0.001"/>
          <body name="r_thigh">
            <joint name="r_hip_pitch" axis="0 1 0" range="-2.0 0.8" class="leg"/>
            <inertial pos="0 0 -0.14" mass="6.0" diaginertia="0.0566 0.0566 0.0108"/>
            <geom name="r_thigh_geom" type="capsule" fromto="0 0 -0.02 0 0 -0.30" size="0.055" class="body"/>
            <body name="r_shank" pos="0 0 -0.32">
              <joint name="r_knee" axis="0 1 0" range="0.0 2.6" class="leg"/>
              <inertial pos="0 0 -0.14" mass="4.2" diaginertia="0.0385 0.0385 0.00525"/>
              <geom name="r_shank_geom" type="capsule" fromto="0 0 -0.03 0 0 -0.27" size="0.045" class="body"/>
              <body name="r_ankle_yaw_link" pos="0 0 -0.32">
                <joint name="r_ankle_yaw" axis="0 0 1" range="-0.8 0.8" class="leg"/>
                <inertial pos="0 0 0.02" mass="0.5" diaginertia="0.001 0.001 0.001"/>
                <body name="r_ankle_pitch_link">
                  <joint name="r_ankle_pitch" axis="0 1 0" range="-1.2 1.0" class="leg"/>
                  <inertial pos="0 0 0" mass="0.5" diaginertia="0.001 0.001 0.001"/>
                  <body name="r_foot">
                    <joint name="r_ankle_roll" axis="1 0 0" range="-0.6 0.6" class="leg"/>
                    <inertial pos="0.025 0 -0.045" mass="2.0" diaginertia="0.0018 0.0039 0.0054"/>
                    <geom name="r_sole_geom" type="box" pos="0.025 0 -0.045" size="0.075 0.05 0.015" class="visual"/>
              <geom name="r_sole_fo_geom" class="corner" pos="0.100 -0.050 -0.055"/>
              <geom name="r_sole_fi_geom" class="corner" pos="0.100 0.050 -0.055"/>
              <geom name="r_sole_bi_geom" class="corner" pos="-0.050 0.050 -0.055"/>
              <geom name="r_sole_bo_geom" class="corner" pos="-0.050 -0.050 -0.055"/>
              <site name="r_sole_fo" pos="0.100 -0.050 -0.060" size="0.004"/>
              <site name="r_sole_fi" pos="0.100 0.050 -0.060" size="0.004"/>
              <site name="r_sole_bi" pos="-0.050 0.050 -0.060" size="0.004"/>
              <site name="r_sole_bo" pos="-0.050 -0.050 -0.060" size="0.004"/>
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
    <motor name="l_hip_yaw" joint="l_hip_yaw" gear="1" ctrlrange="-120 120"/>
    <motor name="l_hip_roll" joint="l_hip_roll" gear="1" ctrlrange="-250 250"/>
    <motor name="l_hip_pitch" joint="l_hip_pitch" gear="1" ctrlrange="-300 300"/>
    <motor name="l_knee" joint="l_knee" gear="1" ctrlrange="-300 300"/>
    <motor name="l_ankle_yaw" joint="l_ankle_yaw" gear="1" ctrlrange="-80 80"/>
    <motor name="l_ankle_pitch" joint="l_ankle_pitch" gear="1" ctrlrange="-200 200"/>
    <motor name="l_ankle_roll" joint="l_ankle_roll" gear="1" ctrlrange="-120 120"/>
    <motor name="r_hip_yaw" joint="r_hip_yaw" gear="1" ctrlrange="-120 120"/>
    <motor name="r_hip_roll" joint="r_hip_roll" gear="1" ctrlrange="-250 250"/>
    <motor name="r_hip_pitch" joint="r_hip_pitch" gear="1" ctrlrange="-300 300"/>
    <motor name="r_knee" joint="r_knee" gear="1" ctrlrange="-300 300"/>
    <motor name="r_ankle_yaw" joint="r_ankle_yaw" gear="1" ctrlrange="-80 80"/>
    <motor name="r_ankle_pitch" joint="r_ankle_pitch" gear="1" ctrlrange="-200 200"/>
    <motor name="r_ankle_roll" joint="r_ankle_roll" gear="1" ctrlrange="-120 120"/>
    <motor name="waist_yaw" joint="waist_yaw" gear="1" ctrlrange="-120 120"/>
    <motor name="waist_roll" joint="waist_roll" gear="1" ctrlrange="-250 250"/>
    <motor name="waist_pitch" joint="waist_pitch" gear="1" ctrlrange="-250 250"/>
    <motor name="l_shoulder_pitch" joint="l_shoulder_pitch" gear="1" ctrlrange="-150 150"/>
    <motor name="l_shoulder_roll" joint="l_shoulder_roll" gear="1" ctrlrange="-150 150"/>
    <motor name="l_shoulder_yaw" joint="l_shoulder_yaw" gear="1" ctrlrange="-80 80"/>
    <motor name="l_elbow" joint="l_elbow" gear="1" ctrlrange="-120 120"/>
    <motor name="l_wrist_yaw" joint="l_wrist_yaw" gear="1" ctrlrange="-40 40"/>
    <motor name="l_wrist_pitch" joint="l_wrist_pitch" gear="1" ctrlrange="-40 40"/>
    <motor name="l_wrist_roll" joint="l_wrist_roll" gear="1" ctrlrange="-40 40"/>
    <motor name="r_shoulder_pitch" joint="r_shoulder_pitch" gear="1" ctrlrange="-150 150"/>
    <motor name="r_shoulder_roll" joint="r_shoulder_roll" gear="1" ctrlrange="-150 150"/>
    <motor name="r_shoulder_yaw" joint="r_shoulder_yaw" gear="1" ctrlrange="-80 80"/>
    <motor name="r_elbow" joint="r_elbow" gear="1" ctrlrange="-120 120"/>
    <motor name="r_wrist_yaw" joint="r_wrist_yaw" gear="1" ctrlrange="-40 40"/>
    <motor name="r_wrist_pitch" joint="r_wrist_pitch" gear="1" ctrlrange="-40 40"/>
    <motor name="r_wrist_roll" joint="r_wrist_roll" gear="1" ctrlrange="-40 40"/>
  </actuator>
</mujoco>
