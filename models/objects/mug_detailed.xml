<!-- Mug, detailed: the body of bodies/mug_detailed.xml under <worldbody>, at the world origin
     (pbd_grasp.sim.scene includes this file and poses the object itself). -->
<mujoco>
  <worldbody>
    <include file="bodies/mug_detailed.xml"/>
  </worldbody>
</mujoco>
