<!-- The grasping cell without hand and objects: physics options, table, floor, light, camera.
     Table frame: origin at the centre of the table top, axes parallel to the world's; the top is at
     world z = 0.75 m. pbd_grasp.sim.scene includes this, the hand and the objects into one model. -->
<mujoco model="pbd_cell">
  <compiler angle="radian" autolimits="true"/>
  <!-- Physics choices (README.md, "Physics", has the measurements behind each):
       1 ms step (the controller's rate). Euler integrator (joint damping is integrated implicitly by
       MuJoCo's Euler; implicitfast cost more, held grasps drift the same). Elliptic cones with impratio 10 keep
       grasped objects from creeping (docs/facts.md section 5; pyramidal cones or impratio 1 let a held
       box creep 3-10x more). Newton converges in 1-3 iterations here; 30 is a cap, not a cost. No noslip pass
       (+60 % per step; the grasps hold without it). Multi-CCD on (MuJoCo 4's default, stated here):
       flat faces against cylinders need several contact points, without them grasps wobble and fail.
       Island discovery off: a cell has one dynamic object, so there is never more than one island to
       solve apart, and the bookkeeping costs ~1 us per step. -->
  <option timestep="0.001" integrator="Euler" cone="elliptic" impratio="10" solver="Newton"
          iterations="30" ls_iterations="10" tolerance="1e-8" noslip_iterations="0">
    <flag multiccd="enable" island="disable"/>
  </option>
  <size memory="4M"/>
  <!-- Geom groups (MuJoCo Menagerie convention): geoms that are only seen are group 2 and never collide;
       geoms that only collide are group 3 (MuJoCo renders groups 0-2 by default, so these are hidden).
       Hand (group 1) and object (group 0) geoms are both seen and touched and keep their groups. -->
  <default>
    <default class="cell_visual">
      <geom group="2" contype="0" conaffinity="0"/>
    </default>
    <default class="cell_collision">
      <geom group="3"/>
    </default>
  </default>
  <visual>
    <global offwidth="1280" offheight="960"/>
    <quality shadowsize="0"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5"/>
  </visual>
  <asset>
    <texture name="table" type="2d" builtin="flat" width="256" height="256" rgb1="0.72 0.72 0.7"
             mark="random" random="0.01" markrgb="0.6 0.6 0.58"/>
    <material name="table" texture="table" texrepeat="2 2"/>
    <texture name="floor" type="2d" builtin="checker" width="256" height="256" rgb1="0.3 0.32 0.35"
             rgb2="0.25 0.27 0.3"/>
    <material name="floor" texture="floor" texrepeat="8 8"/>
  </asset>
  <worldbody>
    <light name="top" pos="0 -0.3 2.5" dir="0 0.1 -1" diffuse="0.6 0.6 0.6" castshadow="false"/>
    <!-- The floor is only seen, never touched (objects stay on the table). -->
    <geom name="floor" type="plane" size="3 3 0.05" material="floor" class="cell_visual"/>
    <!-- Table: 1.2 m x 0.8 m top, 40 mm thick. The box is only seen; what objects and fingers touch is
         the plane "table_top" at its top face (low friction resting surface, mu 0.3): plane-cylinder,
         plane-box and plane-sphere contacts are analytic, box-cylinder ones need (multi-)CCD. A plane
         is infinite for collision; objects are always placed on the top (scene.validate_scene) and
         approaches starting below it are discarded. The box and legs are group 2 (seen, never touched),
         the plane group 3: not rendered (no z-fighting with the box, segmentation renders see the box). -->
    <body name="table" pos="0 0 0.73">
      <geom name="table" type="box" size="0.6 0.4 0.02" material="table" class="cell_visual"/>
      <geom name="table_top" type="plane" size="0.6 0.4 0.01" pos="0 0 0.02" contype="1" conaffinity="3"
            friction="0.3 0.005 0.0001" class="cell_collision"/>
      <geom name="table_leg0" type="box" size="0.025 0.025 0.355" pos="0.55 0.35 -0.375" material="table"
            class="cell_visual"/>
      <geom name="table_leg1" type="box" size="0.025 0.025 0.355" pos="-0.55 0.35 -0.375" material="table"
            class="cell_visual"/>
      <geom name="table_leg2" type="box" size="0.025 0.025 0.355" pos="0.55 -0.35 -0.375" material="table"
            class="cell_visual"/>
      <geom name="table_leg3" type="box" size="0.025 0.025 0.355" pos="-0.55 -0.35 -0.375" material="table"
            class="cell_visual"/>
    </body>
    <!-- Camera above-front of the table (teacher side, -y), looking at the table centre; 640x480 gives
         fx = fy = 240 / tan(fovy / 2) px. -->
    <camera name="table_cam" pos="0 -0.85 1.55" xyaxes="1 0 0 0 0.6852 0.7284" fovy="50"/>
    <!-- A side view for grasp snapshots (paper Fig. 6). -->
    <camera name="grasp_cam" pos="0.55 -0.55 1.15" xyaxes="0.7071 0.7071 0 -0.2294 0.2294 0.9459" fovy="45"/>
  </worldbody>
</mujoco>
