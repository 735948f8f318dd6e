<!-- Mug, detailed: hollow (wall 6 mm, 16 staves at radius 0.037 m, bottom 8 mm) with a handle on +x.
     Outer radius 0.04 m, height 0.095 m, 0.3 kg. Frame at the centre of the primitive cylinder.
     The staves were generated once (../README.md says how); edit them here.
     Body only: ../mug_detailed.xml puts it under <worldbody> for
     pbd_grasp.sim.scene, ../../scene.xml inside a posed <frame>. -->
<mujoco>
  <body name="mug" childclass="object">
    <freejoint name="mug"/>
    <geom name="mug" type="cylinder" size="0.04 0.004" pos="0 0 -0.0435" mass="0.04" material="mug"/>
    <geom name="mug_wall0" type="box" size="0.003 0.0085 0.0435" pos="0.03700 0.00000 0.004" euler="0 0 0.00000" mass="0.014" material="mug"/>
    <geom name="mug_wall1" type="box" size="0.003 0.0085 0.0435" pos="0.03418 0.01416 0.004" euler="0 0 0.39270" mass="0.014" material="mug"/>
    <geom name="mug_wall2" type="box" size="0.003 0.0085 0.0435" pos="0.02616 0.02616 0.004" euler="0 0 0.78540" mass="0.014" material="mug"/>
    <geom name="mug_wall3" type="box" size="0.003 0.0085 0.0435" pos="0.01416 0.03418 0.004" euler="0 0 1.17810" mass="0.014" material="mug"/>
    <geom name="mug_wall4" type="box" size="0.003 0.0085 0.0435" pos="0.00000 0.03700 0.004" euler="0 0 1.57080" mass="0.014" material="mug"/>
    <geom name="mug_wall5" type="box" size="0.003 0.0085 0.0435" pos="-0.01416 0.03418 0.004" euler="0 0 1.96350" mass="0.014" material="mug"/>
    <geom name="mug_wall6" type="box" size="0.003 0.0085 0.0435" pos="-0.02616 0.02616 0.004" euler="0 0 2.35619" mass="0.014" material="mug"/>
    <geom name="mug_wall7" type="box" size="0.003 0.0085 0.0435" pos="-0.03418 0.01416 0.004" euler="0 0 2.74889" mass="0.014" material="mug"/>
    <geom name="mug_wall8" type="box" size="0.003 0.0085 0.0435" pos="-0.03700 0.00000 0.004" euler="0 0 3.14159" mass="0.014" material="mug"/>
    <geom name="mug_wall9" type="box" size="0.003 0.0085 0.0435" pos="-0.03418 -0.01416 0.004" euler="0 0 3.53429" mass="0.014" material="mug"/>
    <geom name="mug_wall10" type="box" size="0.003 0.0085 0.0435" pos="-0.02616 -0.02616 0.004" euler="0 0 3.92699" mass="0.014" material="mug"/>
    <geom name="mug_wall11" type="box" size="0.003 0.0085 0.0435" pos="-0.01416 -0.03418 0.004" euler="0 0 4.31969" mass="0.014" material="mug"/>
    <geom name="mug_wall12" type="box" size="0.003 0.0085 0.0435" pos="-0.00000 -0.03700 0.004" euler="0 0 4.71239" mass="0.014" material="mug"/>
    <geom name="mug_wall13" type="box" size="0.003 0.0085 0.0435" pos="0.01416 -0.03418 0.004" euler="0 0 5.10509" mass="0.014" material="mug"/>
    <geom name="mug_wall14" type="box" size="0.003 0.0085 0.0435" pos="0.02616 -0.02616 0.004" euler="0 0 5.49779" mass="0.014" material="mug"/>
    <geom name="mug_wall15" type="box" size="0.003 0.0085 0.0435" pos="0.03418 -0.01416 0.004" euler="0 0 5.89049" mass="0.014" material="mug"/>
    <geom name="mug_handle_top" type="capsule" size="0.006" fromto="0.04 0 0.03 0.065 0 0.03" mass="0.01"
          material="mug"/>
    <geom name="mug_handle_side" type="capsule" size="0.006" fromto="0.065 0 0.03 0.065 0 -0.025"
          mass="0.01" material="mug"/>
    <geom name="mug_handle_bottom" type="capsule" size="0.006" fromto="0.065 0 -0.025 0.04 0 -0.025"
          mass="0.01" material="mug"/>
  </body>
</mujoco>
