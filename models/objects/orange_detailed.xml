<!-- Orange, detailed: the body of bodies/orange_detailed.xml under <worldbody>, at the world origin
     (pbd_grasp.sim.scene includes this file and poses the object itself). -->
<mujoco>
  <worldbody>
    <include file="bodies/orange_detailed.xml"/>
  </worldbody>
</mujoco>
