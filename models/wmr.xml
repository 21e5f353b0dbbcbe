<mujoco model="wmr">
  <compiler angle="radian"/>
  <option timestep="0.001" impratio="1" tolerance="1e-10" gravity="0 0 -9.81" integrator="implicitfast" cone="elliptic" solver="Newton" iterations="50"/>
  <statistic extent="3" center="0 0 0"/>
  <visual>
    <global offwidth="1920" offheight="1080"/>
    <headlight ambient="0.4 0.4 0.4" diffuse="0.6 0.6 0.6"/>
  </visual>
  <default>
    <default class="/"/>
  </default>
  <asset>
    <texture name="grid" class="/" type="2d" builtin="checker" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3" mark="edge" markrgb="0.5 0.6 0.7" width="512" height="512"/>
    <material name="grid" class="/" texture="grid" texrepeat="4 4" texuniform="true" reflectance="0"/>
    <material name="link" class="/" rgba="0.85 0.55 0.2 1"/>
    <material name="head" class="/" rgba="0.85 0.25 0.2 1"/>
    <material name="wall" class="/" rgba="0.55 0.6 0.65 0.5"/>
    <material name="body" class="/" rgba="0.25 0.45 0.8 1"/>
    <material name="wheel" class="/" rgba="0.15 0.15 0.15 1"/>
  </asset>
  <worldbody>
    <light name="sun" class="/" directional="true" pos="0 0 4" dir="0 0 -1"/>
    <geom name="floor" class="/" type="plane" size="5 5 0.1" material="grid"/>
    <body name="chassis" pos="0 0 0.03">
      <freejoint name="root"/>
      <camera name="track" class="/" pos="0 -0.9 1.2" xyaxes="1 0 0 0 0.8 0.6" mode="track"/>
      <geom name="chassis" class="/" type="box" contype="0" conaffinity="0" size="0.08 0.055 0.02" material="body" mass="0.9"/>
      <geom name="nose" class="/" type="box" contype="0" conaffinity="0" size="0.01 0.01 0.005" mass="0" pos="0.08 0 0.02" rgba="1 0.8 0.1 1"/>
      <geom name="caster_0" class="/" type="sphere" condim="1" priority="1" size="0.01" friction="0 0 0" mass="0" pos="0.07 0 -0.02" rgba="0.6 0.6 0.6 1"/>
      <geom name="caster_1" class="/" type="sphere" condim="1" priority="1" size="0.01" friction="0 0 0" mass="0" pos="-0.07 0 -0.02" rgba="0.6 0.6 0.6 1"/>
      <body name="wheel_right" pos="0 -0.075 0">
        <joint name="wheel_right" class="/" type="hinge" axis="0 1 0" limited="false" damping="0"/>
        <geom name="wheel_right" class="/" type="cylinder" condim="3" size="0.03 0.005" material="wheel" friction="1 0.005 0.0001" mass="0.05" euler="1.570796327 0 0"/>
      </body>
      <body name="wheel_left" pos="0 0.075 0">
        <joint name="wheel_left" class="/" type="hinge" axis="0 1 0" limited="false" damping="0"/>
        <geom name="wheel_left" class="/" type="cylinder" condim="3" size="0.03 0.005" material="wheel" friction="1 0.005 0.0001" mass="0.05" euler="1.570796327 0 0"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <velocity name="servo_right" class="/" ctrllimited="false" forcelimited="true" forcerange="-0.2 0.2" joint="wheel_right" kv="0.05"/>
    <velocity name="servo_left" class="/" ctrllimited="false" forcelimited="true" forcerange="-0.2 0.2" joint="wheel_left" kv="0.05"/>
  </actuator>
</mujoco>
