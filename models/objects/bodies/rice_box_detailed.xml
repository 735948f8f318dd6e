<!-- Rice box, detailed: the box plus its pouring spout on top. Frame at the box centre.
     Body only: ../rice_box_detailed.xml puts it under <worldbody> for
     pbd_grasp.sim.scene, ../../scene.xml inside a posed <frame>. -->
<mujoco>
  <body name="rice_box" childclass="object">
    <freejoint name="rice_box"/>
    <geom name="rice_box" type="box" size="0.07 0.03 0.095" mass="0.49" material="rice_box"/>
    <geom name="rice_box_spout" type="box" size="0.012 0.008 0.006" pos="0.045 0 0.101" mass="0.01"
          material="rice_box"/>
  </body>
</mujoco>
