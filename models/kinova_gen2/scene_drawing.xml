<mujoco model="kinova_gen2_drawing">
  <include file="kinova_gen2.xml"/>
  <visual><headlight diffuse="0.6 0.6 0.6"/><global offwidth="1280" offheight="960"/></visual>
  <worldbody>
    <light pos="0.4 -0.6 1.5" dir="0 0.4 -1"/>
    <geom name="floor" type="plane" size="2 2 0.05" pos="0 0 -0.75" rgba="0.5 0.5 0.55 1" contype="0" conaffinity="0"/>
    <geom name="table" type="box" size="0.6 0.45 0.02" pos="0.3 0 -0.023" rgba="0.55 0.4 0.3 1" contype="1" conaffinity="2"/>
    <body name="drawing_surface" pos="0.45 0.0 0.0" quat="1.0 0.0 0.0 0.0">
      <geom name="surface" type="box" size="0.15 0.1 0.015" pos="0 0 -0.015" rgba="0.95 0.95 0.92 1" contype="1" conaffinity="2" friction="0.3 0.005 0.0001" priority="1" solref="0.02 1" solimp="0.0 0.95 0.002"/>
      <site name="surface_frame" pos="0 0 0" size="0.004" rgba="1 0 0 1"/>
    </body>
  </worldbody>
  <sensor>
    <contact name="pen_contact" geom1="surface" geom2="pen_tip" data="force" reduce="netforce"/>
    <contact name="surface_contacts" geom1="surface" data="found force pos" num="21"/>
  </sensor>
</mujoco>