<!-- Orange, primitive: sphere of radius 0.04 m, 0.2 kg. Rolling friction keeps it from rolling away.
     Body only: ../orange_primitive.xml puts it under <worldbody> for
     pbd_grasp.sim.scene, ../../scene.xml inside a posed <frame>. -->
<mujoco>
  <body name="orange" childclass="object">
    <freejoint name="orange"/>
    <geom name="orange" type="sphere" size="0.04" mass="0.2" condim="6" friction="0.3 0.005 0.002"
          material="orange"/>
  </body>
</mujoco>
