<mujoco model="planar_snake">
  <compiler angle="radian"/>
  <option timestep="0.001" impratio="1" tolerance="1e-10" gravity="0 0 -9.81" integrator="Euler" cone="elliptic" solver="CG" iterations="100"/>
  <statistic extent="2" center="0 0 0"/>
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
  </asset>
  <worldbody>
    <geom name="floor" class="/" type="plane" contype="0" conaffinity="0" size="100 100 0.05" material="grid"/>
    <light name="sun" class="/" directional="true" castshadow="false" pos="0 0 4" dir="0 0 -1" diffuse="0.5 0.5 0.5"/>
    <body name="link_10" pos="0 0 0.02">
      <joint name="root_x" class="/" type="slide" axis="1 0 0" limited="false"/>
      <joint name="root_y" class="/" type="slide" axis="0 1 0" limited="false"/>
      <joint name="root_z" class="/" type="slide" axis="0 0 1" limited="false"/>
      <joint name="root_yaw" class="/" type="hinge" axis="0 0 1" limited="false"/>
      <body name="link_9" pos="-0.14 0 0">
        <joint name="lift_9" class="/" type="slide" axis="0 0 1" limited="false"/>
        <joint name="joint_9" class="/" type="hinge" pos="0.07 0 0" axis="0 0 1" limited="false" damping="0"/>
        <body name="link_8" pos="-0.14 0 0">
          <joint name="lift_8" class="/" type="slide" axis="0 0 1" limited="false"/>
          <joint name="joint_8" class="/" type="hinge" pos="0.07 0 0" axis="0 0 1" limited="false" damping="0"/>
          <body name="link_7" pos="-0.14 0 0">
            <joint name="lift_7" class="/" type="slide" axis="0 0 1" limited="false"/>
            <joint name="joint_7" class="/" type="hinge" pos="0.07 0 0" axis="0 0 1" limited="false" damping="0"/>
            <body name="link_6" pos="-0.14 0 0">
              <joint name="lift_6" class="/" type="slide" axis="0 0 1" limited="false"/>
              <joint name="joint_6" class="/" type="hinge" pos="0.07 0 0" axis="0 0 1" limited="false" damping="0"/>
              <body name="link_5" pos="-0.14 0 0">
                <joint name="lift_5" class="/" type="slide" axis="0 0 1" limited="false"/>
                <joint name="joint_5" class="/" type="hinge" pos="0.07 0 0" axis="0 0 1" limited="false" damping="0"/>
                <body name="link_4" pos="-0.14 0 0">
                  <joint name="lift_4" class="/" type="slide" axis="0 0 1" limited="false"/>
                  <joint name="joint_4" class="/" type="hinge" pos="0.07 0 0" axis="0 0 1" limited="false" damping="0"/>
                  <body name="link_3" pos="-0.14 0 0">
                    <joint name="lift_3" class="/" type="slide" axis="0 0 1" limited="false"/>
                    <joint name="joint_3" class="/" type="hinge" pos="0.07 0 0" axis="0 0 1" limited="false" damping="0"/>
                    <body name="link_2" pos="-0.14 0 0">
                      <joint name="lift_2" class="/" type="slide" axis="0 0 1" limited="false"/>
                      <joint name="joint_2" class="/" type="hinge" pos="0.07 0 0" axis="0 0 1" limited="false" damping="0"/>
                      <body name="link_1" pos="-0.14 0 0">
                        <joint name="lift_1" class="/" type="slide" axis="0 0 1" limited="false"/>
                        <joint name="joint_1" class="/" type="hinge" pos="0.07 0 0" axis="0 0 1" limited="false" damping="0"/>
                        <inertial pos="0 0 0" mass="1" diaginertia="0.0016 0.0016 0.0016"/>
                        <geom name="visual_1" class="/" type="capsule" contype="0" conaffinity="0" group="1" size="0.02 0.05" material="link" mass="0" euler="0 1.570796327 0"/>
                        <geom name="contact_1" class="/" type="capsule" contype="0" conaffinity="0" group="3" size="0.02 0.0001" mass="0" euler="0 1.570796327 0" rgba="0.2 0.8 0.2 0.3"/>
                      </body>
                      <inertial pos="0 0 0" mass="1" diaginertia="0.0016 0.0016 0.0016"/>
                      <geom name="visual_2" class="/" type="capsule" contype="0" conaffinity="0" group="1" size="0.02 0.05" material="link" mass="0" euler="0 1.570796327 0"/>
                      <geom name="contact_2" class="/" type="capsule" contype="0" conaffinity="0" group="3" size="0.02 0.0001" mass="0" euler="0 1.570796327 0" rgba="0.2 0.8 0.2 0.3"/>
                    </body>
                    <inertial pos="0 0 0" mass="1" diaginertia="0.0016 0.0016 0.0016"/>
                    <geom name="visual_3" class="/" type="capsule" contype="0" conaffinity="0" group="1" size="0.02 0.05" material="link" mass="0" euler="0 1.570796327 0"/>
                    <geom name="contact_3" class="/" type="capsule" contype="0" conaffinity="0" group="3" size="0.02 0.0001" mass="0" euler="0 1.570796327 0" rgba="0.2 0.8 0.2 0.3"/>
                  </body>
                  <inertial pos="0 0 0" mass="1" diaginertia="0.0016 0.0016 0.0016"/>
                  <geom name="visual_4" class="/" type="capsule" contype="0" conaffinity="0" group="1" size="0.02 0.05" material="link" mass="0" euler="0 1.570796327 0"/>
                  <geom name="contact_4" class="/" type="capsule" contype="0" conaffinity="0" group="3" size="0.02 0.0001" mass="0" euler="0 1.570796327 0" rgba="0.2 0.8 0.2 0.3"/>
                </body>
                <inertial pos="0 0 0" mass="1" diaginertia="0.0016 0.0016 0.0016"/>
                <geom name="visual_5" class="/" type="capsule" contype="0" conaffinity="0" group="1" size="0.02 0.05" material="link" mass="0" euler="0 1.570796327 0"/>
                <geom name="contact_5" class="/" type="capsule" contype="0" conaffinity="0" group="3" size="0.02 0.0001" mass="0" euler="0 1.570796327 0" rgba="0.2 0.8 0.2 0.3"/>
              </body>
              <inertial pos="0 0 0" mass="1" diaginertia="0.0016 0.0016 0.0016"/>
              <geom name="visual_6" class="/" type="capsule" contype="0" conaffinity="0" group="1" size="0.02 0.05" material="link" mass="0" euler="0 1.570796327 0"/>
              <geom name="contact_6" class="/" type="capsule" contype="0" conaffinity="0" group="3" size="0.02 0.0001" mass="0" euler="0 1.570796327 0" rgba="0.2 0.8 0.2 0.3"/>
            </body>
            <inertial pos="0 0 0" mass="1" diaginertia="0.0016 0.0016 0.0016"/>
            <geom name="visual_7" class="/" type="capsule" contype="0" conaffinity="0" group="1" size="0.02 0.05" material="link" mass="0" euler="0 1.570796327 0"/>
            <geom name="contact_7" class="/" type="capsule" contype="0" conaffinity="0" group="3" size="0.02 0.0001" mass="0" euler="0 1.570796327 0" rgba="0.2 0.8 0.2 0.3"/>
          </body>
          <inertial pos="0 0 0" mass="1" diaginertia="0.0016 0.0016 0.0016"/>
          <geom name="visual_8" class="/" type="capsule" contype="0" conaffinity="0" group="1" size="0.02 0.05" material="link" mass="0" euler="0 1.570796327 0"/>
          <geom name="contact_8" class="/" type="capsule" contype="0" conaffinity="0" group="3" size="0.02 0.0001" mass="0" euler="0 1.570796327 0" rgba="0.2 0.8 0.2 0.3"/>
        </body>
        <inertial pos="0 0 0" mass="1" diaginertia="0.0016 0.0016 0.0016"/>
        <geom name="visual_9" class="/" type="capsule" contype="0" conaffinity="0" group="1" size="0.02 0.05" material="link" mass="0" euler="0 1.570796327 0"/>
        <geom name="contact_9" class="/" type="capsule" contype="0" conaffinity="0" group="3" size="0.02 0.0001" mass="0" euler="0 1.570796327 0" rgba="0.2 0.8 0.2 0.3"/>
      </body>
      <inertial pos="0 0 0" mass="1" diaginertia="0.0016 0.0016 0.0016"/>
      <geom name="visual_10" class="/" type="capsule" contype="0" conaffinity="0" group="1" size="0.02 0.05" material="head" mass="0" euler="0 1.570796327 0"/>
      <geom name="contact_10" class="/" type="capsule" contype="0" conaffinity="0" group="3" size="0.02 0.0001" mass="0" euler="0 1.570796327 0" rgba="0.2 0.8 0.2 0.3"/>
      <camera name="track" class="/" fovy="45" pos="-0.63 0 2.2" xyaxes="1 0 0 0 1 0" mode="trackcom"/>
      <camera name="oblique" class="/" fovy="45" pos="-0.63 -1.6 1.3" xyaxes="1 0 0 0 0.63 0.78" mode="trackcom"/>
    </body>
    <site name="heading_ref" class="/" type="box" group="2" pos="0 0 0.002" size="3 0.006 0.002" rgba="0.1 0.9 0.3 1"/>
  </worldbody>
  <contact>
    <pair name="ground_1" class="/" geom1="contact_1" geom2="floor" condim="3" friction="0.1 0.6 0 0 0" solref="0.002 1" solimp="0 0.95 0.0005 0.5 2"/>
    <pair name="ground_2" class="/" geom1="contact_2" geom2="floor" condim="3" friction="0.1 0.6 0 0 0" solref="0.002 1" solimp="0 0.95 0.0005 0.5 2"/>
    <pair name="ground_3" class="/" geom1="contact_3" geom2="floor" condim="3" friction="0.1 0.6 0 0 0" solref="0.002 1" solimp="0 0.95 0.0005 0.5 2"/>
    <pair name="ground_4" class="/" geom1="contact_4" geom2="floor" condim="3" friction="0.1 0.6 0 0 0" solref="0.002 1" solimp="0 0.95 0.0005 0.5 2"/>
    <pair name="ground_5" class="/" geom1="contact_5" geom2="floor" condim="3" friction="0.1 0.6 0 0 0" solref="0.002 1" solimp="0 0.95 0.0005 0.5 2"/>
    <pair name="ground_6" class="/" geom1="contact_6" geom2="floor" condim="3" friction="0.1 0.6 0 0 0" solref="0.002 1" solimp="0 0.95 0.0005 0.5 2"/>
    <pair name="ground_7" class="/" geom1="contact_7" geom2="floor" condim="3" friction="0.1 0.6 0 0 0" solref="0.002 1" solimp="0 0.95 0.0005 0.5 2"/>
    <pair name="ground_8" class="/" geom1="contact_8" geom2="floor" condim="3" friction="0.1 0.6 0 0 0" solref="0.002 1" solimp="0 0.95 0.0005 0.5 2"/>
    <pair name="ground_9" class="/" geom1="contact_9" geom2="floor" condim="3" friction="0.1 0.6 0 0 0" solref="0.002 1" solimp="0 0.95 0.0005 0.5 2"/>
    <pair name="ground_10" class="/" geom1="contact_10" geom2="floor" condim="3" friction="0.1 0.6 0 0 0" solref="0.002 1" solimp="0 0.95 0.0005 0.5 2"/>
  </contact>
  <actuator>
    <motor name="motor_1" class="/" ctrlrange="-7 7" ctrllimited="true" gear="1" joint="joint_1"/>
    <motor name="motor_2" class="/" ctrlrange="-7 7" ctrllimited="true" gear="1" joint="joint_2"/>
    <motor name="motor_3" class="/" ctrlrange="-7 7" ctrllimited="true" gear="1" joint="joint_3"/>
    <motor name="motor_4" class="/" ctrlrange="-7 7" ctrllimited="true" gear="1" joint="joint_4"/>
    <motor name="motor_5" class="/" ctrlrange="-7 7" ctrllimited="true" gear="1" joint="joint_5"/>
    <motor name="motor_6" class="/" ctrlrange="-7 7" ctrllimited="true" gear="1" joint="joint_6"/>
    <motor name="motor_7" class="/" ctrlrange="-7 7" ctrllimited="true" gear="1" joint="joint_7"/>
    <motor name="motor_8" class="/" ctrlrange="-7 7" ctrllimited="true" gear="1" joint="joint_8"/>
    <motor name="motor_9" class="/" ctrlrange="-7 7" ctrllimited="true" gear="1" joint="joint_9"/>
  </actuator>
</mujoco>
