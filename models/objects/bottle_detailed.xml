<!-- Bottle, detailed: the body of bodies/bottle_detailed.xml under <worldbody>, at the world origin
     (pbd_grasp.sim.scene includes this file and poses the object itself). -->
<mujoco>
  <worldbody>
    <include file="bodies/bottle_detailed.xml"/>
  </worldbody>
</mujoco>
