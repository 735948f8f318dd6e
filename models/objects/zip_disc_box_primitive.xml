<!-- Zip disc box, primitive: the body of bodies/zip_disc_box_primitive.xml under <worldbody>, at the world origin
     (pbd_grasp.sim.scene includes this file and poses the object itself). -->
<mujoco>
  <worldbody>
    <include file="bodies/zip_disc_box_primitive.xml"/>
  </worldbody>
</mujoco>
