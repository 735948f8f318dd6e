<!-- Orange, detailed: slightly oblate (0.041, 0.041, 0.038) m with a stem nub.
     Body only: ../orange_detailed.xml puts it under <worldbody> for
     pbd_grasp.sim.scene, ../../scene.xml inside a posed <frame>. -->
<mujoco>
  <body name="orange" childclass="object">
    <freejoint name="orange"/>
    <geom name="orange" type="ellipsoid" size="0.041 0.041 0.038" mass="0.199" condim="6"
          friction="0.3 0.005 0.002" material="orange"/>
    <geom name="orange_stem" type="cylinder" size="0.004 0.002" pos="0 0 0.038" mass="0.001"
          rgba="0.3 0.4 0.1 1"/>
  </body>
</mujoco>
