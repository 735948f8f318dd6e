<!-- Mug, primitive: the body of bodies/mug_primitive.xml under <worldbody>, at the world origin
     (pbd_grasp.sim.scene includes this file and poses the object itself). -->
<mujoco>
  <worldbody>
    <include file="bodies/mug_primitive.xml"/>
  </worldbody>
</mujoco>
