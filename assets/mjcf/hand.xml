<mujoco model="two_link_hand">
  <!-- A palm and one finger joined by a hinge; units: metres, kilograms, seconds, radians.
       One cell of the object is 5 cm. Every tuned number is explained in README.md. -->
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="hand">
      <joint damping="0.0005" armature="0.00001"/>
      <default class="collision">
        <geom type="box" size="0.0225 0.0225 0.002" group="3" condim="3" friction="0.5 0.005 0.0001"
              solref="0.02 1" solimp="0.9 0.95 0.001" rgba="0.85 0.65 0.45 1"/>
      </default>
      <default class="touch">
        <site type="box" size="0.0235 0.0235 0.0015" group="4" rgba="0.2 0.8 0.2 0.3"/>
      </default>
      <default class="pose">
        <!-- Palm pose servo: one position actuator per Cartesian axis, in the anchor's frame. -->
        <position kp="5000" kv="25" forcerange="-5 5" ctrlrange="-0.2 0.2"/>
        <default class="turn">
          <position kp="4" kv="0.03" forcerange="-0.4 0.4" ctrlrange="-3.2 3.2"/>
        </default>
      </default>
    </default>
  </default>

  <worldbody>
    <!-- The controller's reference: moved once per action to the pose the hand starts from. -->
    <body name="anchor" mocap="true">
      <site name="anchor" type="sphere" size="0.002" group="5"/>
    </body>

    <!-- Palm frame: x = heading (towards the finger), y = left, z = away from the surface. -->
    <body name="palm" childclass="hand">
      <freejoint name="root"/>
      <geom name="palm" class="collision" mass="0.05"/>
      <site name="palm" type="sphere" size="0.002" group="4"/>
      <site name="palm_touch" class="touch" pos="0 0 -0.002"/>
      <!-- Finger: the hinge lies on the palm's front edge at the contact plane, so a bent
           finger swings round the object's edge and lands flat on the next face. -->
      <body name="finger" pos="0.025 0 -0.002">
        <joint name="bend" type="hinge" axis="0 1 0" range="-0.3 1.9"/>
        <geom name="finger" class="collision" pos="0.025 0 0.002" mass="0.02"/>
        <site name="finger" type="sphere" size="0.002" pos="0.025 0 0.002" group="4"/>
        <site name="finger_touch" class="touch" pos="0.025 0 0"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="x" class="pose" site="palm" refsite="anchor" gear="1 0 0 0 0 0"/>
    <position name="y" class="pose" site="palm" refsite="anchor" gear="0 1 0 0 0 0"/>
    <position name="z" class="pose" site="palm" refsite="anchor" gear="0 0 1 0 0 0"/>
    <position name="rx" class="turn" site="palm" refsite="anchor" gear="0 0 0 1 0 0"/>
    <position name="ry" class="turn" site="palm" refsite="anchor" gear="0 0 0 0 1 0"/>
    <position name="rz" class="turn" site="palm" refsite="anchor" gear="0 0 0 0 0 1"/>
    <position name="bend" joint="bend" kp="1.0" kv="0.006" forcerange="-0.06 0.06" ctrlrange="-0.5 2.1"/>
  </actuator>

  <sensor>
    <touch name="palm_touch" site="palm_touch"/>
    <touch name="finger_touch" site="finger_touch"/>
    <!-- The palm's tactile skin: its four strongest contacts, each with its force (normal first),
         point and normal. The surface controller steers by these (haptics/physics/surface.py). -->
    <contact name="palm_contact" geom1="palm" num="4" reduce="maxforce" data="found force pos normal"/>
    <velocimeter name="palm_vel" site="palm"/>
    <gyro name="palm_gyro" site="palm"/>
    <velocimeter name="finger_vel" site="finger"/>
    <gyro name="finger_gyro" site="finger"/>
    <jointpos name="bend" joint="bend"/>
    <framepos name="palm_pos" objtype="site" objname="palm"/>
    <framequat name="palm_quat" objtype="site" objname="palm"/>
    <actuatorpos name="pose_x" actuator="x"/>
    <actuatorpos name="pose_y" actuator="y"/>
    <actuatorpos name="pose_z" actuator="z"/>
    <actuatorpos name="pose_rx" actuator="rx"/>
    <actuatorpos name="pose_ry" actuator="ry"/>
    <actuatorpos name="pose_rz" actuator="rz"/>
  </sensor>
</mujoco>
