<!-- The whole cell to look at: table, cameras and light (scene/cell.xml), the BarrettHand BH8-280
     (barrett_hand/bh280.xml, its mocap palm hanging at its home pose (0, 0.6, 1.4) m, pointing down)
     and the five primitive objects, each with a free joint, resting upright on the table.
     Open it with:  python -m mujoco.viewer --mjcf=models/scene.xml
     Include paths are relative to this file (MuJoCo resolves them from the including file's folder).
     The simulator does not load this file: pbd_grasp.sim.scene composes its own model from the same
     parts (cell, hand, objects/assets.xml, objects/<name>_<variant>.xml) and poses the objects itself.
     The detailed variants share the body names, so one scene holds one variant: to see them, change
     "primitive" to "detailed" below (and the orange's z to 0.788, its rest height is 38 mm).
     Object frames sit at the centre of each primitive; a frame's z is the table top (0.75 m) plus the
     object's rest height (pbd_grasp.sim.scene.REST_HEIGHT_M); x, y and the turn about z are the layout
     of test/unit/test_models.py (LAYOUT). -->
<mujoco model="pbd_cell_scene">
  <include file="scene/cell.xml"/>
  <include file="barrett_hand/bh280.xml"/>
  <include file="objects/assets.xml"/>
  <!-- Where the viewer's free camera starts: from the teacher's side (-y), looking at the table and the
       hand behind it. Only the centre is set: the extent (computed, ~1.8 m) also sets the depth range of
       every render, and with it left alone table_cam renders this scene pixel for pixel as the
       simulator does (test/unit/test_models.py checks it). -->
  <statistic center="0 0.2 1.1"/>
  <visual>
    <global azimuth="90" elevation="-20"/>
  </visual>
  <worldbody>
    <frame name="rice_box_rest" pos="-0.25 0.12 0.845" euler="0 0 0.3">
      <include file="objects/bodies/rice_box_primitive.xml"/>
    </frame>
    <frame name="zip_disc_box_rest" pos="0.05 0.25 0.7725" euler="0 0 -0.4">
      <include file="objects/bodies/zip_disc_box_primitive.xml"/>
    </frame>
    <frame name="mug_rest" pos="0.28 0.15 0.7975" euler="0 0 1.2">
      <include file="objects/bodies/mug_primitive.xml"/>
    </frame>
    <frame name="bottle_rest" pos="0 -0.1 0.865">
      <include file="objects/bodies/bottle_primitive.xml"/>
    </frame>
    <frame name="orange_rest" pos="0.3 -0.15 0.79">
      <include file="objects/bodies/orange_primitive.xml"/>
    </frame>
  </worldbody>
</mujoco>
