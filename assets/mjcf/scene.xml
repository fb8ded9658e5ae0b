<mujoco model="hand_on_cube">
  <!-- For looking at the hand by eye (e.g. `python -m mujoco.viewer --mjcf assets/mjcf/scene.xml`
       on a machine with a display). The runs build their scenes in code (haptics/scene.py),
       with the object as a mesh and the same options; tests/test_scene_xml.py keeps them equal. -->
  <include file="hand.xml"/>
  <option timestep="0.002" integrator="implicitfast" solver="Newton" iterations="30" gravity="0 0 0"/>
  <worldbody>
    <light pos="0.05 0.05 0.5" dir="0 0 -1"/>
    <!-- The 2x2x2 cube of 5 cm cells, spanning [0, 0.1] on every axis. -->
    <geom name="object" type="box" pos="0.05 0.05 0.05" size="0.05 0.05 0.05" rgba="0.55 0.6 0.7 1"
          friction="0.5 0.005 0.0001"/>
  </worldbody>
  <keyframe>
    <!-- Flat on the top at the RL start: palm on the square at the smallest x and y, heading +x,
         pressed 0.1 mm into the surface. -->
    <key name="start" qpos="0.025 0.025 0.1019 1 0 0 0 0" mpos="0.025 0.025 0.102" mquat="1 0 0 0"
         ctrl="0 0 -0.0001 0 0 0 0.005"/>
  </keyframe>
</mujoco>
