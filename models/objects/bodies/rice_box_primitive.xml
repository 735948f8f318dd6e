<!-- Rice box, primitive: one box 0.14 x 0.06 x 0.19 m, 0.5 kg. Frame at the box centre.
     Body only: ../rice_box_primitive.xml puts it under <worldbody> for
     pbd_grasp.sim.scene, ../../scene.xml inside a posed <frame>. -->
<mujoco>
  <body name="rice_box" childclass="object">
    <freejoint name="rice_box"/>
    <geom name="rice_box" type="box" size="0.07 0.03 0.095" mass="0.5" material="rice_box"/>
  </body>
</mujoco>
