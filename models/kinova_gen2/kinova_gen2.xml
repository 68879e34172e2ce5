<mujoco model="kinova_gen2_j2s6s200">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast" cone="elliptic" solver="CG" gravity="0 0 -9.81">
    <flag island="disable"/>
  </option>
  <default>
    <geom contype="2" conaffinity="0" rgba="0.13 0.13 0.14 1" condim="3"/>
  </default>
  <worldbody>
    <body name="base" pos="0 0 0">
      <geom name="base_geom" type="cylinder" size="0.045 0.075" pos="0 0 0.075" rgba="0.13 0.13 0.14 1" contype="0"/>
      <body name="j2s6s200_link_1" pos="0.0 0.0 0.15675" quat="-7.312301077203118e-14 -0.7071067811848163 0.7071067811882787 -7.312301077167311e-14">
        <inertial pos="0.0 -0.001999999999999999 -0.060499999999999984" mass="0.7477" fullinertia="0.00152031725204 0.00152031725204 0.00059816 0.0 0.0 0.0"/>
        <joint name="j2s6s200_joint_1" type="hinge" axis="0 0 1" range="-6.28318530718 6.28318530718" armature="0.02" damping="0.05" frictionloss="0.0"/>
        <geom name="j2s6s200_link_1_ring" type="cylinder" size="0.04725 0.012" rgba="0.72 0.72 0.76 1" contype="0"/>
        <geom name="j2s6s200_link_1_geom" type="capsule" size="0.045" fromto="0 0 0 0.0 0.0016 -0.11875" contype="0" conaffinity="0"/>
        <body name="j2s6s200_link_2" pos="0.0 0.0016 -0.11875" quat="-7.312301077203115e-14 7.31230107716731e-14 -0.7071067811848163 0.7071067811882787">
          <inertial pos="0.0 -0.2065 -0.01" mass="0.99" fullinertia="0.010502207991 0.0007919999999999993 0.010502207991 0.0 0.0 0.0"/>
          <joint name="j2s6s200_joint_2" type="hinge" axis="0 0 1" range="0.820304748437 5.46288055874" armature="0.02" damping="0.05" frictionloss="0.0"/>
          <geom name="j2s6s200_link_2_ring" type="cylinder" size="0.042 0.012" rgba="0.72 0.72 0.76 1" contype="0"/>
          <geom name="j2s6s200_link_2_geom" type="capsule" size="0.04" fromto="0 0 0 0.0 -0.41 0.0"/>
          <body name="j2s6s200_link_3" pos="0.0 -0.41 0.0" quat="-1.0341155355510722e-13 0.0 1.0 0.0">
            <inertial pos="0.0 0.081 -0.0086" mass="0.6763" fullinertia="0.00142022431908 0.000304335 0.00142022431908 0.0 0.0 0.0"/>
            <joint name="j2s6s200_joint_3" type="hinge" axis="0 0 1" range="0.331612557879 5.9515727493" armature="0.02" damping="0.05" frictionloss="0.0"/>
            <geom name="j2s6s200_link_3_ring" type="cylinder" size="0.036750000000000005 0.012" rgba="0.72 0.72 0.76 1" contype="0"/>
            <geom name="j2s6s200_link_3_geom" type="capsule" size="0.035" fromto="0 0 0 0.0 0.2073 -0.0114"/>
            <body name="j2s6s200_link_4" pos="0.0 0.2073 -0.0114" quat="-7.312301077203115e-14 7.31230107716731e-14 -0.7071067811848163 0.7071067811882787">
              <inertial pos="0.0 0.0028848942 -0.0541932613" mass="0.463" fullinertia="0.0004321316048 0.0004321316048 9.26e-05 0.0 0.0 0.0"/>
              <joint name="j2s6s200_joint_4" type="hinge" axis="0 0 1" range="-6.28318530718 6.28318530718" armature="0.005" damping="0.02" frictionloss="0.0"/>
              <geom name="j2s6s200_link_4_ring" type="cylinder" size="0.033600000000000005 0.012" rgba="0.72 0.72 0.76 1" contype="0"/>
              <geom name="j2s6s200_link_4_geom" type="capsule" size="0.032" fromto="0 0 0 0.0 0.0 -0.10375"/>
              <body name="j2s6s200_link_5" pos="0.0 0.0 -0.10375" quat="-7.312301077203115e-14 -7.31230107716731e-14 0.7071067811848163 0.7071067811882787">
                <inertial pos="0.0 0.0497208855 -0.0028562765" mass="0.463" fullinertia="0.0004321316048 9.259999999999997e-05 0.0004321316048 0.0 0.0 0.0"/>
                <joint name="j2s6s200_joint_5" type="hinge" axis="0 0 1" range="0.523598775598 5.75958653158" armature="0.005" damping="0.02" frictionloss="0.0"/>
                <geom name="j2s6s200_link_5_ring" type="cylinder" size="0.033600000000000005 0.012" rgba="0.72 0.72 0.76 1" contype="0"/>
                <geom name="j2s6s200_link_5_geom" type="capsule" size="0.032" fromto="0 0 0 0.0 0.10375 0.0"/>
                <body name="j2s6s200_link_6" pos="0.0 0.10375 0.0" quat="-7.312301077203115e-14 7.31230107716731e-14 -0.7071067811848163 0.7071067811882787">
                  <inertial pos="-9.708737864078194e-05 0.0 -0.06311563363782884" mass="1.03" fullinertia="0.0007916006852657284 0.0006020465870755484 0.0007776346554344522 6.979894533719073e-16 -7.711193253626836e-06 2.710505431213761e-20"/>
                  <joint name="j2s6s200_joint_6" type="hinge" axis="0 0 1" range="-6.28318530718 6.28318530718" armature="0.005" damping="0.02" frictionloss="0.0"/>
                  <geom name="j2s6s200_link_6_ring" type="cylinder" size="0.036750000000000005 0.012" rgba="0.72 0.72 0.76 1" contype="0"/>
                  <geom name="j2s6s200_link_6_geom" type="capsule" size="0.035" fromto="0 0 0 0.0 0.0 -0.12"/>
                  <body name="pen" pos="0 0 0">
                    <inertial pos="0.0 0.0 -0.16" mass="0.05" diaginertia="8.211666666666668e-05 8.211666666666668e-05 9.000000000000001e-07"/>
                    <site name="pen_mount" pos="0 0 0" size="0.005"/>
                    <geom name="pen_body" type="cylinder" size="0.006" fromto="0 0 -0.09 0 0 -0.22" rgba="0.9 0.9 0.2 1" contype="0" mass="0"/>
                    <geom name="pen_tip" type="sphere" size="0.002" pos="0 0 -0.228" rgba="0.1 0.1 0.6 1" mass="0" friction="0.3 0.005 0.0001"/>
                    <site name="pen_tip" pos="0 0 -0.23" quat="0 1 0 0" size="0.002"/>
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
    <motor name="j2s6s200_joint_1_motor" joint="j2s6s200_joint_1" ctrlrange="-25.925 25.925" gear="1"/>
    <motor name="j2s6s200_joint_2_motor" joint="j2s6s200_joint_2" ctrlrange="-25.925 25.925" gear="1"/>
    <motor name="j2s6s200_joint_3_motor" joint="j2s6s200_joint_3" ctrlrange="-25.925 25.925" gear="1"/>
    <motor name="j2s6s200_joint_4_motor" joint="j2s6s200_joint_4" ctrlrange="-5.779999999999999 5.779999999999999" gear="1"/>
    <motor name="j2s6s200_joint_5_motor" joint="j2s6s200_joint_5" ctrlrange="-5.779999999999999 5.779999999999999" gear="1"/>
    <motor name="j2s6s200_joint_6_motor" joint="j2s6s200_joint_6" ctrlrange="-5.779999999999999 5.779999999999999" gear="1"/>
  </actuator>
  <sensor>
    <force name="wrist_force" site="pen_mount"/>
    <torque name="wrist_torque" site="pen_mount"/>
  </sensor>
</mujoco>
