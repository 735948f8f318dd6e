<!-- Bottle, detailed: body (r 0.035, 0.15 m), shoulder (half ellipsoid, 0.04 m), neck and cap. Frame at
     the centre of the primitive cylinder (0.115 m above the table).
     Body only: ../bottle_detailed.xml puts it under <worldbody> for
     pbd_grasp.sim.scene, ../../scene.xml inside a posed <frame>. -->
<mujoco>
  <body name="bottle" childclass="object">
    <freejoint name="bottle"/>
    <geom name="bottle" type="cylinder" size="0.035 0.075" pos="0 0 -0.04" mass="0.4" material="bottle"/>
    <geom name="bottle_shoulder" type="ellipsoid" size="0.035 0.035 0.04" pos="0 0 0.035" mass="0.08"
          material="bottle"/>
    <geom name="bottle_neck" type="cylinder" size="0.013 0.015" pos="0 0 0.08" mass="0.01"
          material="bottle"/>
    <geom name="bottle_cap" type="cylinder" size="0.016 0.01" pos="0 0 0.105" mass="0.01"
          material="bottle_cap"/>
  </body>
</mujoco>
