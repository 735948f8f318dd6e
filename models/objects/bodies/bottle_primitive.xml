<!-- Bottle, primitive: cylinder radius 0.035 m, height 0.23 m, 0.5 kg (a filled 0.5 l bottle).
     Body only: ../bottle_primitive.xml puts it under <worldbody> for
     pbd_grasp.sim.scene, ../../scene.xml inside a posed <frame>. -->
<mujoco>
  <body name="bottle" childclass="object">
    <freejoint name="bottle"/>
    <geom name="bottle" type="cylinder" size="0.035 0.115" mass="0.5" material="bottle"/>
  </body>
</mujoco>
