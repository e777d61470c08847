<!--
  Pepper (SoftBank / Aldebaran) for MuJoCo: primitive geoms and three lathed shells of our own.

  Kinematics follow the public URDF (ros-naoqi pepper_description, Apache-2.0);
  SoftBank's meshes are CC BY-NC-ND and are not used. Every number and its
  source is listed in README.md. Joint names and signs follow NAOqi: positive
  yaw turns left, positive HeadPitch looks down. BaseYaw (a hinge about z)
  stands in for the omnidirectional base's rotation.
-->
<mujoco model="pepper">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="pepper">
      <joint damping="2" armature="0.05"/>
      <position kp="60" dampratio="1"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" density="300" material="white"/>
      </default>
      <default class="collision">
        <geom group="3" rgba="0.5 0.5 0.5 0.3" density="0"/>
      </default>
      <default class="head">
        <joint damping="0" armature="0.01"/>
        <position kp="60" dampratio="1"/>
      </default>
      <default class="arm">
        <joint damping="0.5" armature="0.01"/>
        <position kp="20" dampratio="1"/>
      </default>
    </default>
  </default>

  <asset>
    <!-- lathed shells: scripts/make_shell_meshes.py (trimesh) writes the meshes and their inertials -->
    <mesh name="base_shell" file="meshes/base_shell.obj"/>
    <mesh name="torso_shell" file="meshes/torso_shell.obj"/>
    <mesh name="head_shell" file="meshes/head_shell.obj"/>
    <material name="white" rgba="0.93 0.93 0.92 1"/>
    <material name="grey" rgba="0.35 0.36 0.38 1"/>
    <material name="dark" rgba="0.08 0.08 0.1 1"/>
    <material name="eye" rgba="0.2 0.55 0.95 1" emission="0.6"/>
  </asset>

  <worldbody>
    <body name="base_footprint" childclass="pepper" gravcomp="1">
      <joint name="BaseYaw" axis="0 0 1" range="-6.2832 6.2832" damping="0" armature="0.5"/>
      <body name="base_shell" gravcomp="1">
        <!-- shell:base -->
        <inertial pos="2.60209e-18 -3.03577e-18 0.234242" mass="21.4344" fullinertia="0.771397 0.771397 0.466544 -1.27055e-18 5.0822e-18 -6.09864e-18"/>
        <geom name="base_skirt" class="visual" type="mesh" mesh="base_shell" density="0"/>
      </body>
      <geom name="base_ring" class="visual" type="cylinder" size="0.225 0.012" pos="0 0 0.012" material="grey"/>
      <geom name="sonar_window" class="visual" type="box" size="0.01 0.05 0.02" pos="0.214 0 0.23" material="dark"/>
      <geom class="collision" type="cylinder" size="0.22 0.15" pos="0 0 0.15"/>
      <site name="SonarFront" pos="0.225 0 0.23" euler="0 -0.32289 0" size="0.015" rgba="1 0.4 0 1" group="4"/>
      <site name="SonarBack" pos="-0.225 0 0.23" euler="0 -0.32289 3.14159" size="0.015" rgba="1 0.4 0 1" group="4"/>
      <!-- the wheel motors, a source of the robot's own noise while the base turns -->
      <site name="WheelMotors" pos="0 0 0.07" size="0.015" rgba="0.6 0.6 0.6 1" group="4"/>
      <body name="Tibia" pos="0 0 0.334" gravcomp="1">
        <geom class="collision" type="capsule" size="0.11 0.15" pos="0 0 0.12"/>
        <body name="Hip" pos="0 0 0.268" gravcomp="1">
          <geom class="visual" type="sphere" size="0.1" material="grey"/>
          <body name="torso" pos="0 0 0.079" gravcomp="1">
            <body name="torso_shell" gravcomp="1">
              <!-- shell:torso -->
              <inertial pos="-0.02 -8.67362e-19 0.0900382" mass="4.49418" fullinertia="0.059099 0.059099 0.0293291 -7.94093e-20 2.5411e-19 -1.90582e-19"/>
              <geom name="torso" class="visual" type="mesh" mesh="torso_shell" density="0"/>
            </body>
            <geom name="tablet" class="visual" type="box" size="0.012 0.125 0.085" pos="0.105 0 0.1" material="dark"/>
            <geom class="collision" type="capsule" size="0.12 0.1" pos="-0.02 0 0.12"/>
            <body name="Head" pos="-0.038 0 0.3089" gravcomp="1">
              <joint name="HeadYaw" class="head" axis="0 0 1" range="-2.08567 2.08567"/>
              <geom class="visual" type="capsule" size="0.04 0.03" pos="0 0 0.0" material="grey"/>
              <!-- the neck's HeadYaw and HeadPitch motors (noise while the head moves) -->
              <site name="NeckMotors" pos="0 0 0.02" size="0.012" rgba="0.6 0.6 0.6 1" group="4"/>
              <body name="HeadPitchLink" gravcomp="1">
                <joint name="HeadPitch" class="head" axis="0 1 0" range="-0.706858 0.637045"/>
                <body name="head_shell" gravcomp="1">
                  <!-- shell:head -->
                  <inertial pos="-1.73472e-18 2.81893e-18 0.128191" mass="1.07938" fullinertia="0.00411579 0.00411579 0.00359791 -3.3749e-20 -4.76456e-20 2.77933e-20"/>
                  <geom name="head" class="visual" type="mesh" mesh="head_shell" density="0"/>
                </body>
                <geom name="eye_left" class="visual" type="sphere" size="0.018" pos="0.078 0.035 0.12" material="eye"/>
                <geom name="eye_right" class="visual" type="sphere" size="0.018" pos="0.078 -0.035 0.12" material="eye"/>
                <geom class="collision" type="sphere" size="0.09" pos="0 0 0.13"/>
                <camera name="CameraTop" pos="0.0868 0 0.1631" xyaxes="0 -1 0 0 0 1" fovy="43.7" resolution="640 480"/>
                <!-- the four head microphones: NAO's documented layout, raised by the top cameras' height
                     difference (README.md, Microphones); the head fan behind them -->
                <site name="MicroFront" pos="0.0489 0 0.1711" size="0.006" rgba="0.1 0.8 0.1 1" group="4"/>
                <site name="MicroRear" pos="-0.046 0 0.1766" size="0.006" rgba="0.1 0.8 0.1 1" group="4"/>
                <site name="MicroLeft" pos="-0.0195 0.0606 0.1283" size="0.006" rgba="0.1 0.8 0.1 1" group="4"/>
                <site name="MicroRight" pos="-0.0195 -0.0606 0.1283" size="0.006" rgba="0.1 0.8 0.1 1" group="4"/>
                <site name="HeadFan" pos="-0.06 0 0.12" size="0.01" rgba="0.6 0.6 0.6 1" group="4"/>
              </body>
            </body>
            <body name="RShoulder" pos="-0.057 -0.14974 0.08682" gravcomp="1">
              <joint name="RShoulderPitch" class="arm" axis="0 1 0" range="-2.0857 2.0857"/>
              <geom class="visual" type="sphere" size="0.05" material="grey"/>
              <body name="RBicep" gravcomp="1">
                <joint name="RShoulderRoll" class="arm" axis="0 0 1" range="-1.5621 -0.0087"/>
                <geom class="visual" type="capsule" fromto="0 0 0 0.18 0 0" size="0.045"/>
                <body name="RForeArm" pos="0.1812 -0.015 0" gravcomp="1">
                  <joint name="RElbowRoll" class="arm" axis="0 0 1" range="0.0087 1.5621"/>
                  <geom class="visual" type="capsule" fromto="0 0 0 0.2 0 0" size="0.038"/>
                  <geom class="visual" type="sphere" size="0.04" pos="0.23 0 0" material="grey"/>
                </body>
              </body>
            </body>
            <body name="LShoulder" pos="-0.057 0.14974 0.08682" gravcomp="1">
              <joint name="LShoulderPitch" class="arm" axis="0 1 0" range="-2.0857 2.0857"/>
              <geom class="visual" type="sphere" size="0.05" material="grey"/>
              <body name="LBicep" gravcomp="1">
                <joint name="LShoulderRoll" class="arm" axis="0 0 1" range="0.0087 1.5621"/>
                <geom class="visual" type="capsule" fromto="0 0 0 0.18 0 0" size="0.045"/>
                <body name="LForeArm" pos="0.1812 0.015 0" gravcomp="1">
                  <joint name="LElbowRoll" class="arm" axis="0 0 1" range="-1.5621 -0.0087"/>
                  <geom class="visual" type="capsule" fromto="0 0 0 0.2 0 0" size="0.038"/>
                  <geom class="visual" type="sphere" size="0.04" pos="0.23 0 0" material="grey"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <!-- the torso's collision capsule reaches above the neck: without this the head would stop at
         28 deg down instead of HeadPitch's documented 36.5 deg (the joint's range is the real limit) -->
    <exclude body1="torso" body2="HeadPitchLink"/>
  </contact>

  <actuator>
    <position name="BaseYaw" class="pepper" joint="BaseYaw" kp="3000" inheritrange="1"/>
    <position name="HeadYaw" class="head" joint="HeadYaw" inheritrange="1"/>
    <position name="HeadPitch" class="head" joint="HeadPitch" inheritrange="1"/>
    <position name="RShoulderPitch" class="arm" joint="RShoulderPitch" inheritrange="1"/>
    <position name="RShoulderRoll" class="arm" joint="RShoulderRoll" inheritrange="1"/>
    <position name="RElbowRoll" class="arm" joint="RElbowRoll" inheritrange="1"/>
    <position name="LShoulderPitch" class="arm" joint="LShoulderPitch" inheritrange="1"/>
    <position name="LShoulderRoll" class="arm" joint="LShoulderRoll" inheritrange="1"/>
    <position name="LElbowRoll" class="arm" joint="LElbowRoll" inheritrange="1"/>
  </actuator>

  <keyframe>
    <!-- standing, looking ahead, arms down -->
    <key name="home"
         qpos="0 0 0 1.55 -0.12 0.15 1.55 0.12 -0.15"
         ctrl="0 0 0 1.55 -0.12 0.15 1.55 0.12 -0.15"/>
  </keyframe>
</mujoco>
