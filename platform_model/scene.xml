<!--
  The scene around the rig: what a viewer or a renderer needs, kept out of the model
  (rig.xml). platform_model/build.py compiles this file; nothing here has mass or contact.
-->
<mujoco model="cuebench_scene">
  <include file="rig.xml"/>

  <visual>
    <global offwidth="1280" offheight="720"/>
  </visual>

  <asset>
    <material name="floor" rgba="0.3 0.32 0.35 1"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0 0 6" dir="0 0 -1" directional="true"/>
    <camera name="overview" pos="4.5 -4.5 3.0" xyaxes="0.707 0.707 0 -0.35 0.35 0.87"/>
    <geom name="floor" type="plane" size="4 4 0.05" material="floor"/>
  </worldbody>
</mujoco>
