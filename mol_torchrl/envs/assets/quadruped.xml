<!--
  mol_torchrl quadruped: a 12-DoF quadruped of our own, sized like a small real one
  (about 12.6 kg, base 0.30 m above the floor when standing).

  Naming contract (QuadrupedEnv relies on it; another MJCF must follow it or pass a mapping):
    base body:  "base" (with a free joint and the site "imu")
    legs:       FL, FR, HL, HR (front/hind, left/right)
    joints:     {leg}_hip_abduction, {leg}_hip_flexion, {leg}_knee
    actuators:  same names as their joints, position actuators
    feet:       geoms "{leg}_foot"
    keyframe:   "stand"
  Only the feet and the base collide with the floor; a base contact is a fall (touch sensor
  "base_touch").
-->
<mujoco model="mol_quadruped">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.005" integrator="implicitfast"/>

  <default>
    <joint damping="0.5" armature="0.01" frictionloss="0.05"/>
    <geom contype="0" conaffinity="0" friction="0.9 0.02 0.01" rgba="0.35 0.37 0.42 1"/>
    <position kp="60" kv="1.5" forcerange="-45 45"/>
    <default class="abduction">
      <joint axis="1 0 0" range="-0.6 0.6"/>
      <position ctrlrange="-0.6 0.6"/>
    </default>
    <default class="flexion">
      <joint axis="0 1 0" range="-1.2 2.6"/>
      <position ctrlrange="-1.2 2.6"/>
    </default>
    <default class="knee">
      <joint axis="0 1 0" range="-2.7 -0.5"/>
      <position ctrlrange="-2.7 -0.5"/>
    </default>
    <default class="thigh">
      <geom type="capsule" size="0.022" fromto="0 0 0 0 0 -0.2" mass="0.65" rgba="0.85 0.45 0.12 1"/>
    </default>
    <default class="calf">
      <geom type="capsule" size="0.016" fromto="0 0 0 0 0 -0.2" mass="0.3"/>
    </default>
    <default class="foot">
      <geom type="sphere" size="0.02" pos="0 0 -0.2" mass="0.05" contype="1" conaffinity="1"
            condim="3" friction="1.0 0.02 0.01" rgba="0.1 0.1 0.1 1"/>
    </default>
  </default>

  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.2 0.3 0.4" rgb2="0.3 0.4 0.5"
             width="512" height="512"/>
    <material name="grid" texture="grid" texrepeat="8 8" reflectance="0.1"/>
  </asset>

  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="grid" contype="1" conaffinity="1"/>
    <body name="base" pos="0 0 0.30">
      <freejoint name="root"/>
      <geom name="base" type="box" size="0.21 0.08 0.05" mass="8.0" contype="1" conaffinity="1"
            rgba="0.2 0.22 0.26 1"/>
      <site name="imu" pos="0 0 0"/>
      <site name="base_touch" type="box" size="0.215 0.085 0.055"/>

      <body name="FL_hip" pos="0.18 0.09 0">
        <joint name="FL_hip_abduction" class="abduction"/>
        <geom type="cylinder" size="0.03 0.02" zaxis="0 1 0" mass="0.3"/>
        <body name="FL_thigh" pos="0 0.04 0">
          <joint name="FL_hip_flexion" class="flexion"/>
          <geom class="thigh"/>
          <body name="FL_calf" pos="0 0 -0.2">
            <joint name="FL_knee" class="knee"/>
            <geom class="calf"/>
            <geom name="FL_foot" class="foot"/>
          </body>
        </body>
      </body>
      <body name="FR_hip" pos="0.18 -0.09 0">
        <joint name="FR_hip_abduction" class="abduction"/>
        <geom type="cylinder" size="0.03 0.02" zaxis="0 1 0" mass="0.3"/>
        <body name="FR_thigh" pos="0 -0.04 0">
          <joint name="FR_hip_flexion" class="flexion"/>
          <geom class="thigh"/>
          <body name="FR_calf" pos="0 0 -0.2">
            <joint name="FR_knee" class="knee"/>
            <geom class="calf"/>
            <geom name="FR_foot" class="foot"/>
          </body>
        </body>
      </body>
      <body name="HL_hip" pos="-0.18 0.09 0">
        <joint name="HL_hip_abduction" class="abduction"/>
        <geom type="cylinder" size="0.03 0.02" zaxis="0 1 0" mass="0.3"/>
        <body name="HL_thigh" pos="0 0.04 0">
          <joint name="HL_hip_flexion" class="flexion"/>
          <geom class="thigh"/>
          <body name="HL_calf" pos="0 0 -0.2">
            <joint name="HL_knee" class="knee"/>
            <geom class="calf"/>
            <geom name="HL_foot" class="foot"/>
          </body>
        </body>
      </body>
      <body name="HR_hip" pos="-0.18 -0.09 0">
        <joint name="HR_hip_abduction" class="abduction"/>
        <geom type="cylinder" size="0.03 0.02" zaxis="0 1 0" mass="0.3"/>
        <body name="HR_thigh" pos="0 -0.04 0">
          <joint name="HR_hip_flexion" class="flexion"/>
          <geom class="thigh"/>
          <body name="HR_calf" pos="0 0 -0.2">
            <joint name="HR_knee" class="knee"/>
            <geom class="calf"/>
            <geom name="HR_foot" class="foot"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="FL_hip_abduction" joint="FL_hip_abduction" class="abduction"/>
    <position name="FL_hip_flexion" joint="FL_hip_flexion" class="flexion"/>
    <position name="FL_knee" joint="FL_knee" class="knee"/>
    <position name="FR_hip_abduction" joint="FR_hip_abduction" class="abduction"/>
    <position name="FR_hip_flexion" joint="FR_hip_flexion" class="flexion"/>
    <position name="FR_knee" joint="FR_knee" class="knee"/>
    <position name="HL_hip_abduction" joint="HL_hip_abduction" class="abduction"/>
    <position name="HL_hip_flexion" joint="HL_hip_flexion" class="flexion"/>
    <position name="HL_knee" joint="HL_knee" class="knee"/>
    <position name="HR_hip_abduction" joint="HR_hip_abduction" class="abduction"/>
    <position name="HR_hip_flexion" joint="HR_hip_flexion" class="flexion"/>
    <position name="HR_knee" joint="HR_knee" class="knee"/>
  </actuator>

  <sensor>
    <touch name="base_touch" site="base_touch"/>
  </sensor>

  <keyframe>
    <!-- base height: 2 x 0.2 cos(0.8) + foot radius 0.02 = 0.299 m -->
    <key name="stand"
         qpos="0 0 0.30 1 0 0 0
               0 0.8 -1.6  0 0.8 -1.6  0 0.8 -1.6  0 0.8 -1.6"
         ctrl="0 0.8 -1.6  0 0.8 -1.6  0 0.8 -1.6  0 0.8 -1.6"/>
  </keyframe>
</mujoco>
