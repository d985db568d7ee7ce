<!--
  biped130: an ASIMO-class biped, 1.30 m tall in its nominal pose, 49.9 kg.

  Frames: x forward, y left, z up; the pelvis origin is the midpoint of the two hip
  centres (the hip yaw, roll and pitch axes intersect there). Every moving body has
  exactly one joint, so Pinocchio's MJCF parser and MuJoCo see the same tree.
  Each foot: ankle roll link (foot) -> six-axis force/torque sensor site -> sole
  plate, whose four corner spheres are the only contacts with the floor. The
  compliant rubber bush between sensor and sole is added by the loader when asked
  (wbc.sim.load_mujoco_model); this file is the rigid robot the controller believes in.
  Inertias are explicit so that both libraries read identical numbers.
-->
<mujoco model="biped130">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast"/>

  <default>
    <joint armature="0.05" damping="0.2" frictionloss="0.0"/>
    <geom contype="4" conaffinity="0" rgba="0.85 0.86 0.88 1" density="0"/>
    <site group="4" size="0.005"/>
    <default class="corner">
      <geom type="sphere" size="0.005" contype="2" conaffinity="1" condim="3"
            friction="1.0 0.005 0.0001" solref="0.004 1" solimp="0.95 0.99 0.001"
            rgba="0.9 0.2 0.2 1"/>
    </default>
    <default class="visual">
      <geom contype="0" conaffinity="0"/>
    </default>
  </default>

  <asset>
    <texture name="grid" type="2d" builtin="checker" width="512" height="512"
             rgb1="0.25 0.26 0.28" rgb2="0.32 0.33 0.35"/>
    <material name="grid" texture="grid" texrepeat="8 8" reflectance="0"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0 0 4" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="20 20 0.1" material="grid"
          contype="1" conaffinity="5" friction="1.0 0.005 0.0001"/>

    <body name="pelvis" pos="0 0 0.6598">
      <freejoint name="root"/>
      <inertial pos="0 0 0.05" mass="7.0" diaginertia="0.045 0.030 0.050"/>
      <geom name="pelvis" type="box" size="0.08 0.13 0.06" pos="0 0 0.06"/>

      <!-- torso and head on the waist yaw joint -->
      <body name="torso" pos="0 0 0.12">
        <joint name="waist_yaw" axis="0 0 1" range="-1.5708 1.5708" actuatorfrcrange="-80 80"/>
        <inertial pos="0 0 0.19" mass="18.0" diaginertia="0.40 0.33 0.20"/>
        <geom name="torso" type="box" size="0.10 0.15 0.19" pos="0 0 0.19"/>
        <site name="imu" pos="0 0 0.20"/>
        <body name="head" pos="0 0 0.415">
          <inertial pos="0 0 0" mass="2.5" diaginertia="0.010 0.010 0.010"/>
          <geom name="head" type="sphere" size="0.105"/>
        </body>

        <!-- left arm -->
        <body name="l_shoulder" pos="0 0.19 0.33">
          <joint name="l_shoulder_pitch" axis="0 1 0" range="-3.1416 1.0472" actuatorfrcrange="-40 40"/>
          <inertial pos="0 0.02 0" mass="0.3" diaginertia="0.0004 0.0004 0.0004"/>
          <geom type="sphere" size="0.045"/>
          <body name="l_upper_arm" pos="0 0.03 0">
            <joint name="l_shoulder_roll" axis="1 0 0" range="-0.1745 2.0944" actuatorfrcrange="-40 40"/>
            <inertial pos="0 0 -0.11" mass="1.4" diaginertia="0.0065 0.0065 0.0012"/>
            <geom type="capsule" size="0.04" fromto="0 0 0 0 0 -0.22"/>
            <body name="l_forearm" pos="0 0 -0.22">
              <joint name="l_elbow" axis="0 1 0" range="-2.6180 0" actuatorfrcrange="-30 30"/>
              <inertial pos="0 0 -0.10" mass="1.1" diaginertia="0.0050 0.0050 0.0008"/>
              <geom type="capsule" size="0.035" fromto="0 0 0 0 0 -0.20"/>
            </body>
          </body>
        </body>

        <!-- right arm -->
        <body name="r_shoulder" pos="0 -0.19 0.33">
          <joint name="r_shoulder_pitch" axis="0 1 0" range="-3.1416 1.0472" actuatorfrcrange="-40 40"/>
          <inertial pos="0 -0.02 0" mass="0.3" diaginertia="0.0004 0.0004 0.0004"/>
          <geom type="sphere" size="0.045"/>
          <body name="r_upper_arm" pos="0 -0.03 0">
            <joint name="r_shoulder_roll" axis="1 0 0" range="-2.0944 0.1745" actuatorfrcrange="-40 40"/>
            <inertial pos="0 0 -0.11" mass="1.4" diaginertia="0.0065 0.0065 0.0012"/>
            <geom type="capsule" size="0.04" fromto="0 0 0 0 0 -0.22"/>
            <body name="r_forearm" pos="0 0 -0.22">
              <joint name="r_elbow" axis="0 1 0" range="-2.6180 0" actuatorfrcrange="-30 30"/>
              <inertial pos="0 0 -0.10" mass="1.1" diaginertia="0.0050 0.0050 0.0008"/>
              <geom type="capsule" size="0.035" fromto="0 0 0 0 0 -0.20"/>
            </body>
          </body>
        </body>
      </body>

      <!-- left leg -->
      <body name="l_hip_yaw_link" pos="0 0.08 0">
        <joint name="l_hip_yaw" axis="0 0 1" range="-0.7854 0.7854" actuatorfrcrange="-80 80"/>
        <inertial pos="0 0 0.02" mass="0.5" diaginertia="0.0008 0.0008 0.0008"/>
        <body name="l_hip_roll_link" pos="0 0 0">
          <joint name="l_hip_roll" axis="1 0 0" range="-0.5236 0.7854" actuatorfrcrange="-180 180"/>
          <inertial pos="0 0 0" mass="0.5" diaginertia="0.0008 0.0008 0.0008"/>
          <geom type="sphere" size="0.055"/>
          <body name="l_thigh" pos="0 0 0">
            <joint name="l_hip_pitch" axis="0 1 0" range="-2.0944 0.5236" actuatorfrcrange="-220 220"/>
            <inertial pos="0 0 -0.13" mass="3.6" diaginertia="0.032 0.032 0.006"/>
            <geom type="capsule" size="0.055" fromto="0 0 -0.03 0 0 -0.27"/>
            <body name="l_shin" pos="0 0 -0.30">
              <joint name="l_knee" axis="0 1 0" range="0 2.6180" actuatorfrcrange="-220 220"/>
              <inertial pos="0 0 -0.13" mass="2.2" diaginertia="0.020 0.020 0.003"/>
              <geom type="capsule" size="0.045" fromto="0 0 -0.02 0 0 -0.27"/>
              <body name="l_ankle_pitch_link" pos="0 0 -0.30">
                <joint name="l_ankle_pitch" axis="0 1 0" range="-1.0472 1.0472" actuatorfrcrange="-160 160"/>
                <inertial pos="0 0 0" mass="0.3" diaginertia="0.0004 0.0004 0.0004"/>
                <body name="l_foot" pos="0 0 0">
                  <joint name="l_ankle_roll" axis="1 0 0" range="-0.5236 0.5236" actuatorfrcrange="-100 100"/>
                  <inertial pos="0.01 0 -0.03" mass="1.15" diaginertia="0.0020 0.0045 0.0050"/>
                  <geom type="box" size="0.04 0.035 0.02" pos="0 0 -0.025"/>
                  <body name="l_sole" pos="0 0 -0.05">
                    <site name="l_ft_sensor" pos="0 0 0"/>
                    <inertial pos="0.02 0 -0.015" mass="0.15" diaginertia="0.0003 0.0006 0.0008"/>
                    <geom class="visual" type="box" size="0.11 0.06 0.012" pos="0.02 0 -0.018" rgba="0.3 0.3 0.35 1"/>
                    <site name="l_sole_center" pos="0 0 -0.03"/>
                    <site name="l_toe_left" pos="0.13 0.06 -0.03"/>
                    <site name="l_toe_right" pos="0.13 -0.06 -0.03"/>
                    <site name="l_heel_left" pos="-0.09 0.06 -0.03"/>
                    <site name="l_heel_right" pos="-0.09 -0.06 -0.03"/>
                    <geom class="corner" pos="0.13 0.06 -0.025"/>
                    <geom class="corner" pos="0.13 -0.06 -0.025"/>
                    <geom class="corner" pos="-0.09 0.06 -0.025"/>
                    <geom class="corner" pos="-0.09 -0.06 -0.025"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <!-- right leg -->
      <body name="r_hip_yaw_link" pos="0 -0.08 0">
        <joint name="r_hip_yaw" axis="0 0 1" range="-0.7854 0.7854" actuatorfrcrange="-80 80"/>
        <inertial pos="0 0 0.02" mass="0.5" diaginertia="0.0008 0.0008 0.0008"/>
        <body name="r_hip_roll_link" pos="0 0 0">
          <joint name="r_hip_roll" axis="1 0 0" range="-0.7854 0.5236" actuatorfrcrange="-180 180"/>
          <inertial pos="0 0 0" mass="0.5" diaginertia="0.0008 0.0008 0.0008"/>
          <geom type="sphere" size="0.055"/>
          <body name="r_thigh" pos="0 0 0">
            <joint name="r_hip_pitch" axis="0 1 0" range="-2.0944 0.5236" actuatorfrcrange="-220 220"/>
            <inertial pos="0 0 -0.13" mass="3.6" diaginertia="0.032 0.032 0.006"/>
            <geom type="capsule" size="0.055" fromto="0 0 -0.03 0 0 -0.27"/>
            <body name="r_shin" pos="0 0 -0.30">
              <joint name="r_knee" axis="0 1 0" range="0 2.6180" actuatorfrcrange="-220 220"/>
              <inertial pos="0 0 -0.13" mass="2.2" diaginertia="0.020 0.020 0.003"/>
              <geom type="capsule" size="0.045" fromto="0 0 -0.02 0 0 -0.27"/>
              <body name="r_ankle_pitch_link" pos="0 0 -0.30">
                <joint name="r_ankle_pitch" axis="0 1 0" range="-1.0472 1.0472" actuatorfrcrange="-160 160"/>
                <inertial pos="0 0 0" mass="0.3" diaginertia="0.0004 0.0004 0.0004"/>
                <body name="r_foot" pos="0 0 0">
                  <joint name="r_ankle_roll" axis="1 0 0" range="-0.5236 0.5236" actuatorfrcrange="-100 100"/>
                  <inertial pos="0.01 0 -0.03" mass="1.15" diaginertia="0.0020 0.0045 0.0050"/>
                  <geom type="box" size="0.04 0.035 0.02" pos="0 0 -0.025"/>
                  <body name="r_sole" pos="0 0 -0.05">
                    <site name="r_ft_sensor" pos="0 0 0"/>
                    <inertial pos="0.02 0 -0.015" mass="0.15" diaginertia="0.0003 0.0006 0.0008"/>
                    <geom class="visual" type="box" size="0.11 0.06 0.012" pos="0.02 0 -0.018" rgba="0.3 0.3 0.35 1"/>
                    <site name="r_sole_center" pos="0 0 -0.03"/>
                    <site name="r_toe_left" pos="0.13 0.06 -0.03"/>
                    <site name="r_toe_right" pos="0.13 -0.06 -0.03"/>
                    <site name="r_heel_left" pos="-0.09 0.06 -0.03"/>
                    <site name="r_heel_right" pos="-0.09 -0.06 -0.03"/>
                    <geom class="corner" pos="0.13 0.06 -0.025"/>
                    <geom class="corner" pos="0.13 -0.06 -0.025"/>
                    <geom class="corner" pos="-0.09 0.06 -0.025"/>
                    <geom class="corner" pos="-0.09 -0.06 -0.025"/>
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
    <motor name="waist_yaw" joint="waist_yaw"/>
    <motor name="l_shoulder_pitch" joint="l_shoulder_pitch"/>
    <motor name="l_shoulder_roll" joint="l_shoulder_roll"/>
    <motor name="l_elbow" joint="l_elbow"/>
    <motor name="r_shoulder_pitch" joint="r_shoulder_pitch"/>
    <motor name="r_shoulder_roll" joint="r_shoulder_roll"/>
    <motor name="r_elbow" joint="r_elbow"/>
    <motor name="l_hip_yaw" joint="l_hip_yaw"/>
    <motor name="l_hip_roll" joint="l_hip_roll"/>
    <motor name="l_hip_pitch" joint="l_hip_pitch"/>
    <motor name="l_knee" joint="l_knee"/>
    <motor name="l_ankle_pitch" joint="l_ankle_pitch"/>
    <motor name="l_ankle_roll" joint="l_ankle_roll"/>
    <motor name="r_hip_yaw" joint="r_hip_yaw"/>
    <motor name="r_hip_roll" joint="r_hip_roll"/>
    <motor name="r_hip_pitch" joint="r_hip_pitch"/>
    <motor name="r_knee" joint="r_knee"/>
    <motor name="r_ankle_pitch" joint="r_ankle_pitch"/>
    <motor name="r_ankle_roll" joint="r_ankle_roll"/>
  </actuator>

  <sensor>
    <force name="l_ft_force" site="l_ft_sensor"/>
    <torque name="l_ft_torque" site="l_ft_sensor"/>
    <force name="r_ft_force" site="r_ft_sensor"/>
    <torque name="r_ft_torque" site="r_ft_sensor"/>
    <gyro name="imu_gyro" site="imu"/>
    <accelerometer name="imu_accel" site="imu"/>
    <framequat name="imu_quat_truth" objtype="site" objname="imu"/>
    <jointpos name="enc_waist_yaw" joint="waist_yaw"/>
  </sensor>
</mujoco>
