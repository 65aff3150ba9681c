<!-- d2a-bench pick-and-place scene: table, floor and lights.
     Included by d2a_bench/sim/scene.py, which adds the Franka Panda (loaded from the
     installed gymnasium-robotics package), the camera and the object pool.
     World frame: z up, origin at the robot base on the table top (z = 0). -->
<mujocoinclude>
  <asset>
    <texture name="table_wood" type="2d" file="../textures/table_wood.png"/>
    <material name="table_top" texture="table_wood" texrepeat="2 2" texuniform="true" specular="0.1" shininess="0.1"/>
    <texture name="floor_checker" type="2d" builtin="checker" rgb1="0.32 0.34 0.38" rgb2="0.26 0.28 0.31" width="256" height="256"/>
    <material name="floor" texture="floor_checker" texrepeat="8 8" specular="0"/>
    <material name="table_leg" rgba="0.25 0.2 0.16 1"/>
  </asset>
  <worldbody>
    <light name="key" pos="1.2 0.6 2.2" dir="-0.45 -0.25 -1" directional="true" diffuse="0.75 0.75 0.75" specular="0.15 0.15 0.15" castshadow="false"/>
    <light name="fill" pos="-0.5 -0.8 2.0" dir="0.3 0.4 -1" directional="true" diffuse="0.35 0.35 0.38" specular="0 0 0" castshadow="false"/>
    <geom name="floor" type="plane" pos="0 0 -0.75" size="4 4 0.1" material="floor" contype="0" conaffinity="0"/>
    <!-- table: top surface at z = 0; its size and centre are set from the env YAML -->
    <geom name="table" type="box" pos="0.45 0 -0.02" size="0.6 0.5 0.02" material="table_top" contype="1" conaffinity="3" friction="0.8 0.005 0.0001"/>
  </worldbody>
</mujocoinclude>
