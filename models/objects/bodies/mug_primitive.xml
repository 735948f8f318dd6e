<!-- Mug, primitive: solid cylinder radius 0.04 m, height 0.095 m, 0.3 kg (not hollow, no handle).
     Body only: ../mug_primitive.xml puts it under <worldbody> for
     pbd_grasp.sim.scene, ../../scene.xml inside a posed <frame>. -->
<mujoco>
  <body name="mug" childclass="object">
    <freejoint name="mug"/>
    <geom name="mug" type="cylinder" size="0.04 0.0475" mass="0.3" material="mug"/>
  </body>
</mujoco>
