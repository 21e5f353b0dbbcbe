<mujoco model="channel_snake">
  <compiler angle="radian"/>
  <option timestep="0.001" impratio="1000" tolerance="1e-10" gravity="0 0 0" integrator="Euler" cone="elliptic" solver="Newton" iterations="100"/>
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
    <geom name="floor" class="/" type="plane" contype="0" conaffinity="0" size="5 100 0.05" material="grid" pos="0 0 -0.02"/>
    <light name="sun" class="/" directional="true" castshadow="false" pos="0.075 0 4" dir="0 0 -1" diffuse="0.5 0.5 0.5"/>
    <geom name="wall_left" class="/" type="plane" contype="0" conaffinity="0" group="3" size="0.05 50 0.01" material="wall" pos="0 0 0" euler="0 1.570796327 0"/>
    <geom name="wall_right" class="/" type="plane" contype="0" conaffinity="0" group="3" size="0.05 50 0.01" material="wall" pos="0.15 0 0" euler="0 -1.570796327 0"/>
    <geom name="wall_left_visual" class="/" type="box" contype="0" conaffinity="0" group="1" size="0.005 50 0.03" material="wall" pos="-0.005 0 0"/>
    <geom name="wall_right_visual" class="/" type="box" contype="0" conaffinity="0" group="1" size="0.005 50 0.03" material="wall" pos="0.155 0 0"/>
    <body name="link_10" pos="0 0 0">
      <joint name="root_x" class="/" type="slide" axis="1 0 0" limited="false"/>
      <joint name="root_y" class="/" type="slide" axis="0 1 0" limited="false"/>
      <joint name="root_yaw" class="/" type="hinge" axis="0 0 1" limited="false"/>
      <body name="link_9" pos="-0.2 0 0">
        <joint name="joint_9" class="/" type="hinge" pos="0.1 0 0" axis="0 0 1" limited="false" damping="0"/>
        <body name="link_8" pos="-0.2 0 0">
          <joint name="joint_8" class="/" type="hinge" pos="0.1 0 0" axis="0 0 1" limited="false" damping="0"/>
          <body name="link_7" pos="-0.2 0 0">
            <joint name="joint_7" class="/" type="hinge" pos="0.1 0 0" axis="0 0 1" limited="false" damping="0"/>
            <body name="link_6" pos="-0.2 0 0">
              <joint name="joint_6" class="/" type="hinge" pos="0.1 0 0" axis="0 0 1" limited="false" damping="0"/>
              <body name="link_5" pos="-0.2 0 0">
                <joint name="joint_5" class="/" type="hinge" pos="0.1 0 0" axis="0 0 1" limited="false" damping="0"/>
                <body name="link_4" pos="-0.2 0 0">
                  <joint name="joint_4" class="/" type="hinge" pos="0.1 0 0" axis="0 0 1" limited="false" damping="0"/>
                  <body name="link_3" pos="-0.2 0 0">
                    <joint name="joint_3" class="/" type="hinge" pos="0.1 0 0" axis="0 0 1" limited="false" damping="0"/>
                    <body name="link_2" pos="-0.2 0 0">
                      <joint name="joint_2" class="/" type="hinge" pos="0.1 0 0" axis="0 0 1" limited="false" damping="0"/>
                      <body name="link_1" pos="-0.2 0 0">
                        <joint name="joint_1" class="/" type="hinge" pos="0.1 0 0" axis="0 0 1" limited="false" damping="0"/>
                        <inertial pos="0 0 0" mass="1" diaginertia="0.0026 0.0026 0.0026"/>
                        <geom name="ellipse_1" class="/" type="ellipsoid" contype="0" conaffinity="0" size="0.1 0.02 0.02" material="link" mass="0" margin="0.001"/>
                      </body>
                      <inertial pos="0 0 0" mass="1" diaginertia="0.0026 0.0026 0.0026"/>
                      <geom name="ellipse_2" class="/" type="ellipsoid" contype="0" conaffinity="0" size="0.1 0.02 0.02" material="link" mass="0" margin="0.001"/>
                    </body>
                    <inertial pos="0 0 0" mass="1" diaginertia="0.0026 0.0026 0.0026"/>
                    <geom name="ellipse_3" class="/" type="ellipsoid" contype="0" conaffinity="0" size="0.1 0.02 0.02" material="link" mass="0" margin="0.001"/>
                  </body>
                  <inertial pos="0 0 0" mass="1" diaginertia="0.0026 0.0026 0.0026"/>
                  <geom name="ellipse_4" class="/" type="ellipsoid" contype="0" conaffinity="0" size="0.1 0.02 0.02" material="link" mass="0" margin="0.001"/>
                </body>
                <inertial pos="0 0 0" mass="1" diaginertia="0.0026 0.0026 0.0026"/>
                <geom name="ellipse_5" class="/" type="ellipsoid" contype="0" conaffinity="0" size="0.1 0.02 0.02" material="link" mass="0" margin="0.001"/>
              </body>
              <inertial pos="0 0 0" mass="1" diaginertia="0.0026 0.0026 0.0026"/>
              <geom name="ellipse_6" class="/" type="ellipsoid" contype="0" conaffinity="0" size="0.1 0.02 0.02" material="link" mass="0" margin="0.001"/>
            </body>
            <inertial pos="0 0 0" mass="1" diaginertia="0.0026 0.0026 0.0026"/>
            <geom name="ellipse_7" class="/" type="ellipsoid" contype="0" conaffinity="0" size="0.1 0.02 0.02" material="link" mass="0" margin="0.001"/>
          </body>
          <inertial pos="0 0 0" mass="1" diaginertia="0.0026 0.0026 0.0026"/>
          <geom name="ellipse_8" class="/" type="ellipsoid" contype="0" conaffinity="0" size="0.1 0.02 0.02" material="link" mass="0" margin="0.001"/>
        </body>
        <inertial pos="0 0 0" mass="1" diaginertia="0.0026 0.0026 0.0026"/>
        <geom name="ellipse_9" class="/" type="ellipsoid" contype="0" conaffinity="0" size="0.1 0.02 0.02" material="link" mass="0" margin="0.001"/>
      </body>
      <inertial pos="0 0 0" mass="1" diaginertia="0.0026 0.0026 0.0026"/>
      <geom name="ellipse_10" class="/" type="ellipsoid" contype="0" conaffinity="0" size="0.1 0.02 0.02" material="head" mass="0" margin="0.001"/>
      <camera name="track" class="/" fovy="50" pos="-0.9 -1.25 2" xyaxes="1 0 0 0 0.87 0.5" mode="trackcom"/>
      <camera name="top" class="/" fovy="45" pos="-0.9 0 1.6" xyaxes="1 0 0 0 1 0" mode="trackcom"/>
    </body>
    <site name="heading_ref" class="/" type="box" group="2" pos="0.075 0 -0.0194" size="0.004 50 0.0005" rgba="0.1 0.9 0.3 0.8"/>
  </worldbody>
  <contact>
    <pair name="wall_left_1" class="/" geom1="ellipse_1" geom2="wall_left" condim="1" friction="0.5 0.5 0 0 0" solref="-1213.144442 -0.4887108518" solreffriction="-0.3286517012 -3.286517012" solimp="0.000149113845 0.0005 0.014716615 0.01 12" margin="0.001"/>
    <pair name="wall_right_1" class="/" geom1="ellipse_1" geom2="wall_right" condim="1" friction="0.5 0.5 0 0 0" solref="-1213.144442 -0.4887108518" solreffriction="-0.3286517012 -3.286517012" solimp="0.000149113845 0.0005 0.014716615 0.01 12" margin="0.001"/>
    <pair name="wall_left_2" class="/" geom1="ellipse_2" geom2="wall_left" condim="1" friction="0.5 0.5 0 0 0" solref="-966.9412264 -0.3895287767" solreffriction="-0.2619530438 -2.619530438" solimp="0.000149113845 0.0005 0.014716615 0.01 12" margin="0.001"/>
    <pair name="wall_right_2" class="/" geom1="ellipse_2" geom2="wall_right" condim="1" friction="0.5 0.5 0 0 0" solref="-966.9412264 -0.3895287767" solreffriction="-0.2619530438 -2.619530438" solimp="0.000149113845 0.0005 0.014716615 0.01 12" margin="0.001"/>
    <pair name="wall_left_3" class="/" geom1="ellipse_3" geom2="wall_left" condim="1" friction="0.5 0.5 0 0 0" solref="-941.0017272 -0.3790791432" solreffriction="-0.254925801 -2.54925801" solimp="0.000149113845 0.0005 0.014716615 0.01 12" margin="0.001"/>
    <pair name="wall_right_3" class="/" geom1="ellipse_3" geom2="wall_right" condim="1" friction="0.5 0.5 0 0 0" solref="-941.0017272 -0.3790791432" solreffriction="-0.254925801 -2.54925801" solimp="0.000149113845 0.0005 0.014716615 0.01 12" margin="0.001"/>
    <pair name="wall_left_4" class="/" geom1="ellipse_4" geom2="wall_left" condim="1" friction="0.5 0.5 0 0 0" solref="-938.2691206 -0.3779783225" solreffriction="-0.2541855133 -2.541855133" solimp="0.000149113845 0.0005 0.014716615 0.01 12" margin="0.001"/>
    <pair name="wall_right_4" class="/" geom1="ellipse_4" geom2="wall_right" condim="1" friction="0.5 0.5 0 0 0" solref="-938.2691206 -0.3779783225" solreffriction="-0.2541855133 -2.541855133" solimp="0.000149113845 0.0005 0.014716615 0.01 12" margin="0.001"/>
    <pair name="wall_left_5" class="/" geom1="ellipse_5" geom2="wall_left" condim="1" friction="0.5 0.5 0 0 0" solref="-937.9843788 -0.3778636153" solreffriction="-0.2541083742 -2.541083742" solimp="0.000149113845 0.0005 0.014716615 0.01 12" margin="0.001"/>
    <pair name="wall_right_5" class="/" geom1="ellipse_5" geom2="wall_right" condim="1" friction="0.5 0.5 0 0 0" solref="-937.9843788 -0.3778636153" solreffriction="-0.2541083742 -2.541083742" solimp="0.000149113845 0.0005 0.014716615 0.01 12" margin="0.001"/>
    <pair name="wall_left_6" class="/" geom1="ellipse_6" geom2="wall_left" condim="1" friction="0.5 0.5 0 0 0" solref="-937.9843788 -0.3778636153" solreffriction="-0.2541083742 -2.541083742" solimp="0.000149113845 0.0005 0.014716615 0.01 12" margin="0.001"/>
    <pair name="wall_right_6" class="/" geom1="ellipse_6" geom2="wall_right" condim="1" friction="0.5 0.5 0 0 0" solref="-937.9843788 -0.3778636153" solreffriction="-0.2541083742 -2.541083742" solimp="0.000149113845 0.0005 0.014716615 0.01 12" margin="0.001"/>
    <pair name="wall_left_7" class="/" geom1="ellipse_7" geom2="wall_left" condim="1" friction="0.5 0.5 0 0 0" solref="-938.2691206 -0.3779783225" solreffriction="-0.2541855133 -2.541855133" solimp="0.000149113845 0.0005 0.014716615 0.01 12" margin="0.001"/>
    <pair name="wall_right_7" class="/" geom1="ellipse_7" geom2="wall_right" condim="1" friction="0.5 0.5 0 0 0" solref="-938.2691206 -0.3779783225" solreffriction="-0.2541855133 -2.541855133" solimp="0.000149113845 0.0005 0.014716615 0.01 12" margin="0.001"/>
    <pair name="wall_left_8" class="/" geom1="ellipse_8" geom2="wall_left" condim="1" friction="0.5 0.5 0 0 0" solref="-941.0017272 -0.3790791432" solreffriction="-0.254925801 -2.54925801" solimp="0.000149113845 0.0005 0.014716615 0.01 12" margin="0.001"/>
    <pair name="wall_right_8" class="/" geom1="ellipse_8" geom2="wall_right" condim="1" friction="0.5 0.5 0 0 0" solref="-941.0017272 -0.3790791432" solreffriction="-0.254925801 -2.54925801" solimp="0.000149113845 0.0005 0.014716615 0.01 12" margin="0.001"/>
    <pair name="wall_left_9" class="/" geom1="ellipse_9" geom2="wall_left" condim="1" friction="0.5 0.5 0 0 0" solref="-966.9412264 -0.3895287767" solreffriction="-0.2619530438 -2.619530438" solimp="0.000149113845 0.0005 0.014716615 0.01 12" margin="0.001"/>
    <pair name="wall_right_9" class="/" geom1="ellipse_9" geom2="wall_right" condim="1" friction="0.5 0.5 0 0 0" solref="-966.9412264 -0.3895287767" solreffriction="-0.2619530438 -2.619530438" solimp="0.000149113845 0.0005 0.014716615 0.01 12" margin="0.001"/>
    <pair name="wall_left_10" class="/" geom1="ellipse_10" geom2="wall_left" condim="1" friction="0.5 0.5 0 0 0" solref="-1213.144442 -0.4887108518" solreffriction="-0.3286517012 -3.286517012" solimp="0.000149113845 0.0005 0.014716615 0.01 12" margin="0.001"/>
    <pair name="wall_right_10" class="/" geom1="ellipse_10" geom2="wall_right" condim="1" friction="0.5 0.5 0 0 0" solref="-1213.144442 -0.4887108518" solreffriction="-0.3286517012 -3.286517012" solimp="0.000149113845 0.0005 0.014716615 0.01 12" margin="0.001"/>
  </contact>
  <actuator>
    <motor name="motor_1" class="/" ctrllimited="false" gear="1" joint="joint_1"/>
    <motor name="motor_2" class="/" ctrllimited="false" gear="1" joint="joint_2"/>
    <motor name="motor_3" class="/" ctrllimited="false" gear="1" joint="joint_3"/>
    <motor name="motor_4" class="/" ctrllimited="false" gear="1" joint="joint_4"/>
    <motor name="motor_5" class="/" ctrllimited="false" gear="1" joint="joint_5"/>
    <motor name="motor_6" class="/" ctrllimited="false" gear="1" joint="joint_6"/>
    <motor name="motor_7" class="/" ctrllimited="false" gear="1" joint="joint_7"/>
    <motor name="motor_8" class="/" ctrllimited="false" gear="1" joint="joint_8"/>
    <motor name="motor_9" class="/" ctrllimited="false" gear="1" joint="joint_9"/>
  </actuator>
</mujoco>
