<!-- Orange, primitive: the body of bodies/orange_primitive.xml under <worldbody>, at the world origin
     (pbd_grasp.sim.scene includes this file and poses the object itself). -->
<mujoco>
  <worldbody>
    <include file="bodies/orange_primitive.xml"/>
  </worldbody>
</mujoco>
