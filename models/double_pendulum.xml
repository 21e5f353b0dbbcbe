<mujoco model="double_pendulum">
  <compiler angle="radian"/>
  <option timestep="0.001" impratio="1" tolerance="1e-10" gravity="0 0 -9.81" integrator="RK4" cone="elliptic" solver="Newton" iterations="100"/>
  <statistic extent="4" center="0 0 0"/>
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
    <material name="rod" class="/" rgba="0.85 0.55 0.2 1"/>
    <material name="bob" class="/" rgba="0.85 0.25 0.2 1"/>
  </asset>
  <worldbody>
    <light name="sun" class="/" directional="true" pos="0 -3 4" dir="0 0.6 -1"/>
    <camera name="track" class="/" pos="0 -6.5 0" xyaxes="1 0 0 0 0 1"/>
    <geom name="pivot" class="/" type="box" contype="0" conaffinity="0" size="0.08 0.04 0.04" rgba="0.3 0.3 0.35 1"/>
    <geom name="backdrop" class="/" type="box" contype="0" conaffinity="0" size="6 0.01 6" pos="0 0.3 0" rgba="0.16 0.24 0.32 1"/>
    <body name="link_1" pos="0 0 0">
      <joint name="shoulder" class="/" type="hinge" axis="0 1 0" limited="false" armature="0" damping="0"/>
      <inertial pos="0 0 1" mass="1" diaginertia="1e-09 1e-09 1e-09"/>
      <geom name="rod_1" class="/" type="capsule" contype="0" conaffinity="0" size="0.02" material="rod" mass="0" density="0" fromto="0 0 0 0 0 1"/>
      <geom name="bob_1" class="/" type="sphere" contype="0" conaffinity="0" size="0.07" material="bob" mass="0" density="0" pos="0 0 1"/>
      <body name="link_2" pos="0 0 1">
        <joint name="elbow" class="/" type="hinge" axis="0 1 0" limited="false" armature="0" damping="0"/>
        <inertial pos="0 0 1" mass="1" diaginertia="1e-09 1e-09 1e-09"/>
        <geom name="rod_2" class="/" type="capsule" contype="0" conaffinity="0" size="0.02" material="rod" mass="0" density="0" fromto="0 0 0 0 0 1"/>
        <geom name="bob_2" class="/" type="sphere" contype="0" conaffinity="0" size="0.07" material="bob" mass="0" density="0" pos="0 0 1"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="shoulder_motor" class="/" ctrllimited="false" gear="1" joint="shoulder"/>
  </actuator>
</mujoco>
