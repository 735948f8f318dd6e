<!-- Bottle, primitive: the body of bodies/bottle_primitive.xml under <worldbody>, at the world origin
     (pbd_grasp.sim.scene includes this file and poses the object itself). -->
<mujoco>
  <worldbody>
    <include file="bodies/bottle_primitive.xml"/>
  </worldbody>
</mujoco>
