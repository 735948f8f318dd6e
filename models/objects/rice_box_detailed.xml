<!-- Rice box, detailed: the body of bodies/rice_box_detailed.xml under <worldbody>, at the world origin
     (pbd_grasp.sim.scene includes this file and poses the object itself). -->
<mujoco>
  <worldbody>
    <include file="bodies/rice_box_detailed.xml"/>
  </worldbody>
</mujoco>
