<!-- Zip disc box, primitive: one box 0.11 x 0.11 x 0.045 m lying flat, 0.25 kg. Frame at the centre.
     Body only: ../zip_disc_box_primitive.xml puts it under <worldbody> for
     pbd_grasp.sim.scene, ../../scene.xml inside a posed <frame>. -->
<mujoco>
  <body name="zip_disc_box" childclass="object">
    <freejoint name="zip_disc_box"/>
    <geom name="zip_disc_box" type="box" size="0.055 0.055 0.0225" mass="0.25" material="zip_disc_box"/>
  </body>
</mujoco>
