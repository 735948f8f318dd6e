<!-- Zip disc box, detailed: tray plus a lid that overhangs by 2 mm and covers the top 15 mm.
     Body only: ../zip_disc_box_detailed.xml puts it under <worldbody> for
     pbd_grasp.sim.scene, ../../scene.xml inside a posed <frame>. -->
<mujoco>
  <body name="zip_disc_box" childclass="object">
    <freejoint name="zip_disc_box"/>
    <geom name="zip_disc_box" type="box" size="0.053 0.053 0.0225" mass="0.19" material="zip_disc_box"/>
    <geom name="zip_disc_box_lid" type="box" size="0.055 0.055 0.0075" pos="0 0 0.015" mass="0.06"
          material="zip_disc_box"/>
  </body>
</mujoco>
