<!--
  Franka Emika Panda, 7-DOF, as the *plant*: what mjharness simulates and the controller never reads.

  Sources (see ../docs or the README): kinematics from Franka's modified-DH table (as MuJoCo body
  offsets), joint/torque limits from the Franka Control Interface documentation, link inertias from
  Gaz et al. 2019 (centre of mass and inertia about it, in each link frame), rotor armature 0.1 and
  viscous damping 1 N·m·s/rad per joint after MuJoCo Menagerie (a modelling choice, not identified).

  Coulomb friction (`frictionloss`, N·m) is half of Gaz et al.'s phi1 per joint: their identified law
  tau_f = phi1/(1+exp(-phi2 (qd+phi3))) - phi1/(1+exp(-phi2 phi3)) swings over phi1 between large
  negative and large positive speeds, i.e. a Coulomb level of phi1/2 about a small offset.
    joint        1       2       3       4       5       6       7
    phi1/2   0.2731  0.4361  0.3203  0.6397  0.4195  0.1515  0.2824
  Scenarios override damping, frictionloss and armature per joint (the friction study does).

  Geoms are primitive capsules for display only: no collisions (contype = conaffinity = 0), and they
  carry no mass (every body has an explicit <inertial>).
-->
<mujoco model="panda">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="0.001" integrator="Euler" gravity="0 0 -9.81"/>

  <default>
    <joint type="hinge" axis="0 0 1" armature="0.1" damping="1" limited="true"/>
    <geom type="capsule" contype="0" conaffinity="0" size="0.06" rgba="0.92 0.92 0.95 1"/>
    <motor ctrllimited="true" gear="1"/>
  </default>

  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.01" rgba="0.35 0.38 0.42 1"/>
    <light pos="0 0 3" dir="0 0 -1" directional="true"/>
    <body name="link0">
      <inertial pos="-0.041018 -0.00014 0.049974" mass="0.629769"
                fullinertia="0.00315 0.00388 0.004285 8.2904e-7 0.00015 8.2299e-6"/>
      <geom type="cylinder" fromto="0 0 0 0 0 0.14" size="0.07" rgba="0.3 0.3 0.32 1"/>
      <body name="link1" pos="0 0 0.333">
        <inertial pos="0.003875 0.002081 -0.04762" mass="4.970684"
                  fullinertia="0.70337 0.70661 0.009117 -0.000139 0.006772 0.019169"/>
        <joint name="joint1" range="-2.8973 2.8973" frictionloss="0.2731"/>
        <geom fromto="0 0 -0.19 0 0 -0.03"/>
        <body name="link2" quat="0.70710678 -0.70710678 0 0">
          <inertial pos="-0.003141 -0.02872 0.003495" mass="0.646926"
                    fullinertia="0.007962 0.02811 0.025995 -0.003925 0.010254 0.000704"/>
          <joint name="joint2" range="-1.7628 1.7628" frictionloss="0.4361"/>
          <geom fromto="0 0 -0.06 0 0 0.06"/>
          <geom fromto="0 0 0 0 -0.22 0"/>
          <body name="link3" pos="0 -0.316 0" quat="0.70710678 0.70710678 0 0">
            <inertial pos="0.027518 0.039252 -0.066502" mass="3.228604"
                      fullinertia="0.037242 0.036155 0.01083 -0.004761 -0.011396 -0.012805"/>
            <joint name="joint3" range="-2.8973 2.8973" frictionloss="0.3203"/>
            <geom fromto="0 0 -0.1 0 0 -0.02"/>
            <geom fromto="0 0 0 0.0825 0 0" size="0.055"/>
            <body name="link4" pos="0.0825 0 0" quat="0.70710678 0.70710678 0 0">
              <inertial pos="-0.05317 0.104419 0.027454" mass="3.587895"
                        fullinertia="0.025853 0.019552 0.028323 0.007796 -0.001332 0.008641"/>
              <joint name="joint4" range="-3.0718 -0.0698" frictionloss="0.6397"/>
              <geom fromto="0 0 -0.05 0 0 0.05" size="0.055"/>
              <geom fromto="0 0 0 -0.0825 0.12 0" size="0.055"/>
              <body name="link5" pos="-0.0825 0.384 0" quat="0.70710678 -0.70710678 0 0">
                <inertial pos="-0.011953 0.041065 -0.038437" mass="1.225946"
                          fullinertia="0.035549 0.029474 0.008627 -0.002117 -0.004037 0.000229"/>
                <joint name="joint5" range="-2.8973 2.8973" frictionloss="0.4195"/>
                <geom fromto="0 0 -0.26 0 0 -0.04" size="0.05"/>
                <body name="link6" quat="0.70710678 0.70710678 0 0">
                  <inertial pos="0.060149 -0.014117 -0.010517" mass="1.666555"
                            fullinertia="0.001964 0.004354 0.005433 0.000109 -0.001158 0.000341"/>
                  <joint name="joint6" range="-0.0175 3.7525" frictionloss="0.1515"/>
                  <geom fromto="0 0 -0.04 0 0 0.04" size="0.05"/>
                  <geom fromto="0 0 0 0.088 0 0" size="0.045"/>
                  <body name="link7" pos="0.088 0 0" quat="0.70710678 0.70710678 0 0">
                    <inertial pos="0.010517 -0.004252 0.061597" mass="0.735522"
                              fullinertia="0.012516 0.010027 0.004815 -0.000428 -0.001196 -0.000741"/>
                    <joint name="joint7" range="-2.8973 2.8973" frictionloss="0.2824"/>
                    <geom type="cylinder" fromto="0 0 0 0 0 0.107" size="0.04" rgba="0.3 0.3 0.32 1"/>
                    <site name="flange" pos="0 0 0.107" size="0.01"/>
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
    <motor name="motor1" joint="joint1" ctrlrange="-87 87"/>
    <motor name="motor2" joint="joint2" ctrlrange="-87 87"/>
    <motor name="motor3" joint="joint3" ctrlrange="-87 87"/>
    <motor name="motor4" joint="joint4" ctrlrange="-87 87"/>
    <motor name="motor5" joint="joint5" ctrlrange="-12 12"/>
    <motor name="motor6" joint="joint6" ctrlrange="-12 12"/>
    <motor name="motor7" joint="joint7" ctrlrange="-12 12"/>
  </actuator>
</mujoco>
