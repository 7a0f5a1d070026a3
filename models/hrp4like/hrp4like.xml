<!-- HRP-4-like humanoid: our own model from HRP-4 published figures (see README.md). Apache-2.0. -->
<mujoco model="hrp4like">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast">
    <!-- One robot on the floor is one constraint island: finding islands costs 5 % of a step and splits nothing. -->
    <flag island="disable"/>
  </option>

  <default>
    <default class="hrp4like">
      <joint damping="0.2" armature="0.01"/>
      <position inheritrange="1"/>
      <site group="4" rgba="1 0.3 0.3 1"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" density="0" rgba="0.75 0.75 0.8 1"/>
      </default>
      <default class="collision">
        <geom contype="1" conaffinity="0" group="3" density="0" rgba="0.6 0.3 0.3 0.5" condim="3" friction="0.8 0.02 0.001"/>
        <!-- The sole: a soft contact's friction lets a loaded sole slide at R f / b (regularisation R from solimp,
             damping b = 2 / timeconst). solref 0.002 (the 2 ms floor at a 1 ms step) and solimp 0.99 hold it
             (README, "Contact"): with 0.005 / 0.95 it crept 2-3 mm/s at |f_t| / f_z = 0.35. -->
        <default class="foot">
          <geom type="box" size="0.112 0.065 0.01" condim="4" friction="1.0 0.02 0.001" solref="0.002 1" solimp="0.99 0.999 0.001" priority="1"/>
        </default>
      </default>
      <default class="hip">
        <joint armature="0.1" damping="0.5"/>
        <position kp="4000" kv="80" forcerange="-150 150"/>
      </default>
      <default class="knee">
        <joint armature="0.1" damping="0.5"/>
        <position kp="4000" kv="80" forcerange="-200 200"/>
      </default>
      <default class="ankle">
        <joint armature="0.1" damping="0.5"/>
        <position kp="4000" kv="80" forcerange="-150 150"/>
      </default>
      <default class="chest">
        <joint armature="0.1" damping="0.5"/>
        <position kp="4000" kv="80" forcerange="-150 150"/>
      </default>
      <default class="neck">
        <joint armature="0.01" damping="0.1"/>
        <position kp="50" kv="1" forcerange="-10 10"/>
      </default>
      <default class="shoulder">
        <joint armature="0.05" damping="0.2"/>
        <position kp="200" kv="5" forcerange="-60 60"/>
      </default>
      <default class="elbow">
        <joint armature="0.05" damping="0.2"/>
        <position kp="200" kv="5" forcerange="-40 40"/>
      </default>
      <default class="wrist">
        <joint armature="0.01" damping="0.05"/>
        <position kp="50" kv="1" forcerange="-15 15"/>
      </default>
      <default class="finger">
        <joint armature="0.001" damping="0.01"/>
        <position kp="5" kv="0.1" forcerange="-5 5"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="base_link" pos="0 0 0.862" childclass="hrp4like">
      <freejoint name="root"/>
      <inertial pos="0 0 -0.01" mass="6" diaginertia="0.0436 0.0226 0.0466"/>
      <geom class="visual" type="box" size="0.08 0.13 0.07" pos="0 0 -0.01"/>
      <geom class="collision" type="box" size="0.08 0.13 0.07" pos="0 0 -0.01"/>
      <site name="imu" size="0.01"/>
      <body name="left_hip_yaw_link" pos="0 0.0875 -0.07">
        <inertial pos="0 0 0.03" mass="0.5" diaginertia="0.000416667 0.000416667 0.000533333"/>
        <joint name="left_hip_yaw" class="hip" axis="0 0 1" range="-0.78539816 0.78539816"/>
        <geom class="visual" type="cylinder" size="0.04 0.03" pos="0 0 0.03"/>
        <body name="left_hip_roll_link">
          <inertial pos="0 0 0" mass="0.6" diaginertia="0.00064 0.000725 0.000725"/>
          <joint name="left_hip_roll" class="hip" axis="1 0 0" range="-0.43633231 0.43633231"/>
          <geom class="visual" type="box" size="0.045 0.04 0.04"/>
          <body name="left_thigh_link">
            <inertial pos="0 0 -0.15" mass="3.5" diaginertia="0.0402978 0.0402978 0.00583333"/>
            <joint name="left_hip_pitch" class="hip" axis="0 1 0" range="-1.34390352 0.41887902"/>
            <geom class="visual" type="capsule" size="0.05" fromto="0 0 0 0 0 -0.358"/>
            <geom class="collision" type="capsule" size="0.05" fromto="0 0 -0.06 0 0 -0.298"/>
            <body name="left_shank_link" pos="0 0 -0.358">
              <inertial pos="0 0 -0.15" mass="2" diaginertia="0.0204468 0.0204468 0.00213333"/>
              <joint name="left_knee" class="knee" axis="0 1 0" range="0.0122173 2.17642558"/>
              <geom class="visual" type="capsule" size="0.045" fromto="0 0 0 0 0 -0.341"/>
              <geom class="collision" type="capsule" size="0.045" fromto="0 0 0 0 0 -0.251"/>
              <body name="left_ankle_pitch_link" pos="0 0 -0.341">
                <inertial pos="0 0 0" mass="0.3" diaginertia="0.00018 0.00018 0.00018"/>
                <joint name="left_ankle_pitch" class="ankle" axis="0 1 0" range="-0.98960169 0.26703538"/>
                <geom class="visual" type="box" size="0.03 0.03 0.03"/>
                <body name="left_foot">
                  <inertial pos="0.01 0 -0.06" mass="1" diaginertia="0.00140833 0.00354167 0.00453333"/>
                  <joint name="left_ankle_roll" class="ankle" axis="1 0 0" range="-0.59341195 0.59341195"/>
                  <geom class="visual" type="box" size="0.03 0.035 0.03" pos="0 0 -0.03"/>
                  <geom class="visual" type="box" size="0.112 0.065 0.0215" pos="0 0 -0.0495"/>
                  <body name="left_sole_link" pos="0 0 -0.093">
                    <!-- Light sole plate: its sensors read the ground reaction (plate weight 0.098 N). -->
                    <inertial pos="0 0 0.01" mass="0.01" diaginertia="1.44167e-05 4.21467e-05 5.58967e-05"/>
                    <geom name="left_sole" class="foot" pos="0 0 0.01"/>
                    <site name="left_sole" size="0.01"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="right_hip_yaw_link" pos="0 -0.0875 -0.07">
        <inertial pos="0 0 0.03" mass="0.5" diaginertia="0.000416667 0.000416667 0.000533333"/>
        <joint name="right_hip_yaw" class="hip" axis="0 0 1" range="-0.78539816 0.78539816"/>
        <geom class="visual" type="cylinder" size="0.04 0.03" pos="0 0 0.03"/>
        <body name="right_hip_roll_link">
          <inertial pos="0 0 0" mass="0.6" diaginertia="0.00064 0.000725 0.000725"/>
          <joint name="right_hip_roll" class="hip" axis="1 0 0" range="-0.43633231 0.43633231"/>
          <geom class="visual" type="box" size="0.045 0.04 0.04"/>
          <body name="right_thigh_link">
            <inertial pos="0 0 -0.15" mass="3.5" diaginertia="0.0402978 0.0402978 0.00583333"/>
            <joint name="right_hip_pitch" class="hip" axis="0 1 0" range="-1.34390352 0.41887902"/>
            <geom class="visual" type="capsule" size="0.05" fromto="0 0 0 0 0 -0.358"/>
            <geom class="collision" type="capsule" size="0.05" fromto="0 0 -0.06 0 0 -0.298"/>
            <body name="right_shank_link" pos="0 0 -0.358">
              <inertial pos="0 0 -0.15" mass="2" diaginertia="0.0204468 0.0204468 0.00213333"/>
              <joint name="right_knee" class="knee" axis="0 1 0" range="0.0122173 2.17642558"/>
              <geom class="visual" type="capsule" size="0.045" fromto="0 0 0 0 0 -0.341"/>
              <geom class="collision" type="capsule" size="0.045" fromto="0 0 0 0 0 -0.251"/>
              <body name="right_ankle_pitch_link" pos="0 0 -0.341">
                <inertial pos="0 0 0" mass="0.3" diaginertia="0.00018 0.00018 0.00018"/>
                <joint name="right_ankle_pitch" class="ankle" axis="0 1 0" range="-0.98960169 0.26703538"/>
                <geom class="visual" type="box" size="0.03 0.03 0.03"/>
                <body name="right_foot">
                  <inertial pos="0.01 0 -0.06" mass="1" diaginertia="0.00140833 0.00354167 0.00453333"/>
                  <joint name="right_ankle_roll" class="ankle" axis="1 0 0" range="-0.59341195 0.59341195"/>
                  <geom class="visual" type="box" size="0.03 0.035 0.03" pos="0 0 -0.03"/>
                  <geom class="visual" type="box" size="0.112 0.065 0.0215" pos="0 0 -0.0495"/>
                  <body name="right_sole_link" pos="0 0 -0.093">
                    <!-- Light sole plate: its sensors read the ground reaction (plate weight 0.098 N). -->
                    <inertial pos="0 0 0.01" mass="0.01" diaginertia="1.44167e-05 4.21467e-05 5.58967e-05"/>
                    <geom name="right_sole" class="foot" pos="0 0 0.01"/>
                    <site name="right_sole" size="0.01"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="chest_pitch_link" pos="0 0 0.1">
        <inertial pos="0 0 0" mass="0.5" diaginertia="0.00075 0.000416667 0.000866667"/>
        <joint name="chest_pitch" class="chest" axis="0 1 0" range="-0.20943951 0.52359878"/>
        <geom class="visual" type="cylinder" size="0.05 0.04" quat="0.7071068 0.7071068 0 0"/>
        <body name="torso_link">
          <inertial pos="0 0 0.15" mass="8.68" diaginertia="0.1302 0.0940333 0.0940333"/>
          <joint name="chest_yaw" class="chest" axis="0 0 1" range="-0.61086524 0.61086524"/>
          <geom class="visual" type="box" size="0.1 0.15 0.15" pos="0 0 0.16"/>
          <geom class="collision" type="box" size="0.1 0.15 0.15" pos="0 0 0.16"/>
          <site name="torso" pos="0 0 0.15" size="0.01"/>
          <body name="neck_yaw_link" pos="0 0 0.36">
            <inertial pos="0 0 0" mass="0.2" diaginertia="8.33333e-05 8.33333e-05 8.33333e-05"/>
            <joint name="neck_yaw" class="neck" axis="0 0 1" range="-1.04719755 1.04719755"/>
            <geom class="visual" type="capsule" size="0.025" fromto="0 0 -0.06 0 0 0"/>
            <body name="head_link">
              <inertial pos="0 0 0.088" mass="1.3" diaginertia="0.00628333 0.00628333 0.00554667"/>
              <joint name="neck_pitch" class="neck" axis="0 1 0" range="-0.34906585 0.6981317"/>
              <geom name="head" class="visual" type="sphere" size="0.1" pos="0 0 0.088"/>
              <geom class="collision" type="sphere" size="0.1" pos="0 0 0.088"/>
            </body>
          </body>
          <body name="left_shoulder_pitch_link" pos="0 0.17 0.29">
            <inertial pos="0 0 0" mass="0.3" diaginertia="0.00018 0.00018 0.00018"/>
            <joint name="left_shoulder_pitch" class="shoulder" axis="0 1 0" range="-3.14159265 1.04719755"/>
            <geom class="visual" type="sphere" size="0.045"/>
            <body name="left_shoulder_roll_link">
              <inertial pos="0 0 -0.02" mass="0.3" diaginertia="0.00018 0.00018 0.00018"/>
              <joint name="left_shoulder_roll" class="shoulder" axis="1 0 0" range="-0.17453293 1.74532925"/>
              <body name="left_upper_arm_link">
                <inertial pos="0 0 -0.12" mass="1.1" diaginertia="0.00779066 0.00779066 0.000898333"/>
                <joint name="left_shoulder_yaw" class="shoulder" axis="0 0 1" range="-1.57079633 1.57079633"/>
                <geom class="visual" type="capsule" size="0.035" fromto="0 0 -0.02 0 0 -0.283"/>
                <body name="left_forearm_link" pos="0 0 -0.283">
                  <inertial pos="0 0 -0.1" mass="0.7" diaginertia="0.0034041 0.0034041 0.00042"/>
                  <joint name="left_elbow" class="elbow" axis="0 1 0" range="-2.26892803 0"/>
                  <geom class="visual" type="capsule" size="0.03" fromto="0 0 0 0 0 -0.234"/>
                  <geom class="collision" type="capsule" size="0.03" fromto="0 0 -0.04 0 0 -0.204"/>
                  <body name="left_wrist_yaw_link" pos="0 0 -0.234">
                    <inertial pos="0 0 0" mass="0.2" diaginertia="6.83333e-05 6.83333e-05 8.33333e-05"/>
                    <joint name="left_wrist_yaw" class="wrist" axis="0 0 1" range="-1.57079633 1.57079633"/>
                    <geom class="visual" type="sphere" size="0.028"/>
                    <body name="left_wrist_pitch_link">
                      <inertial pos="0 0 0" mass="0.15" diaginertia="4e-05 4e-05 4e-05"/>
                      <joint name="left_wrist_pitch" class="wrist" axis="0 1 0" range="-1.04719755 1.04719755"/>
                      <body name="left_wrist_roll_link">
                        <inertial pos="0 0 -0.01" mass="0.15" diaginertia="3.125e-05 3.125e-05 4e-05"/>
                        <joint name="left_wrist_roll" class="wrist" axis="1 0 0" range="-1.04719755 1.04719755"/>
                        <body name="left_hand_link" pos="0 0 -0.03">
                          <!-- Hand below all wrist joints: the wrist F/T site is its origin (the flange). -->
                          <inertial pos="0 0 -0.05" mass="0.3" diaginertia="0.00041 0.00029 0.0002"/>
                          <geom class="visual" type="box" size="0.02 0.04 0.05" pos="0 0 -0.05"/>
                          <geom class="collision" type="box" size="0.02 0.04 0.05" pos="0 0 -0.05"/>
                          <site name="left_wrist_ft" size="0.008"/>
                          <site name="left_hand" pos="0.03 0 -0.07" size="0.012"/>
                          <body name="left_finger_link" pos="0.02 0 -0.02">
                            <inertial pos="0.01 0 -0.04" mass="0.05" diaginertia="4.16667e-05 2.83333e-05 1.66667e-05"/>
                            <joint name="left_finger" class="finger" axis="0 -1 0" range="0 1.04719755"/>
                            <geom class="visual" type="box" size="0.01 0.03 0.04" pos="0.01 0 -0.04"/>
                          </body>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
          <body name="right_shoulder_pitch_link" pos="0 -0.17 0.29">
            <inertial pos="0 0 0" mass="0.3" diaginertia="0.00018 0.00018 0.00018"/>
            <joint name="right_shoulder_pitch" class="shoulder" axis="0 1 0" range="-3.14159265 1.04719755"/>
            <geom class="visual" type="sphere" size="0.045"/>
            <body name="right_shoulder_roll_link">
              <inertial pos="0 0 -0.02" mass="0.3" diaginertia="0.00018 0.00018 0.00018"/>
              <joint name="right_shoulder_roll" class="shoulder" axis="1 0 0" range="-1.74532925 0.17453293"/>
              <body name="right_upper_arm_link">
                <inertial pos="0 0 -0.12" mass="1.1" diaginertia="0.00779066 0.00779066 0.000898333"/>
                <joint name="right_shoulder_yaw" class="shoulder" axis="0 0 1" range="-1.57079633 1.57079633"/>
                <geom class="visual" type="capsule" size="0.035" fromto="0 0 -0.02 0 0 -0.283"/>
                <body name="right_forearm_link" pos="0 0 -0.283">
                  <inertial pos="0 0 -0.1" mass="0.7" diaginertia="0.0034041 0.0034041 0.00042"/>
                  <joint name="right_elbow" class="elbow" axis="0 1 0" range="-2.26892803 0"/>
                  <geom class="visual" type="capsule" size="0.03" fromto="0 0 0 0 0 -0.234"/>
                  <geom class="collision" type="capsule" size="0.03" fromto="0 0 -0.04 0 0 -0.204"/>
                  <body name="right_wrist_yaw_link" pos="0 0 -0.234">
                    <inertial pos="0 0 0" mass="0.2" diaginertia="6.83333e-05 6.83333e-05 8.33333e-05"/>
                    <joint name="right_wrist_yaw" class="wrist" axis="0 0 1" range="-1.57079633 1.57079633"/>
                    <geom class="visual" type="sphere" size="0.028"/>
                    <body name="right_wrist_pitch_link">
                      <inertial pos="0 0 0" mass="0.15" diaginertia="4e-05 4e-05 4e-05"/>
                      <joint name="right_wrist_pitch" class="wrist" axis="0 1 0" range="-1.04719755 1.04719755"/>
                      <body name="right_wrist_roll_link">
                        <inertial pos="0 0 -0.01" mass="0.15" diaginertia="3.125e-05 3.125e-05 4e-05"/>
                        <joint name="right_wrist_roll" class="wrist" axis="1 0 0" range="-1.04719755 1.04719755"/>
                        <body name="right_hand_link" pos="0 0 -0.03">
                          <!-- Hand below all wrist joints: the wrist F/T site is its origin (the flange). -->
                          <inertial pos="0 0 -0.05" mass="0.3" diaginertia="0.00041 0.00029 0.0002"/>
                          <geom class="visual" type="box" size="0.02 0.04 0.05" pos="0 0 -0.05"/>
                          <geom class="collision" type="box" size="0.02 0.04 0.05" pos="0 0 -0.05"/>
                          <site name="right_wrist_ft" size="0.008"/>
                          <site name="right_hand" pos="0.03 0 -0.07" size="0.012"/>
                          <body name="right_finger_link" pos="0.02 0 -0.02">
                            <inertial pos="0.01 0 -0.04" mass="0.05" diaginertia="4.16667e-05 2.83333e-05 1.66667e-05"/>
                            <joint name="right_finger" class="finger" axis="0 1 0" range="0 1.04719755"/>
                            <geom class="visual" type="box" size="0.01 0.03 0.04" pos="0.01 0 -0.04"/>
                          </body>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="left_hip_yaw" joint="left_hip_yaw" class="hip"/>
    <position name="left_hip_roll" joint="left_hip_roll" class="hip"/>
    <position name="left_hip_pitch" joint="left_hip_pitch" class="hip"/>
    <position name="left_knee" joint="left_knee" class="knee"/>
    <position name="left_ankle_pitch" joint="left_ankle_pitch" class="ankle"/>
    <position name="left_ankle_roll" joint="left_ankle_roll" class="ankle"/>
    <position name="right_hip_yaw" joint="right_hip_yaw" class="hip"/>
    <position name="right_hip_roll" joint="right_hip_roll" class="hip"/>
    <position name="right_hip_pitch" joint="right_hip_pitch" class="hip"/>
    <position name="right_knee" joint="right_knee" class="knee"/>
    <position name="right_ankle_pitch" joint="right_ankle_pitch" class="ankle"/>
    <position name="right_ankle_roll" joint="right_ankle_roll" class="ankle"/>
    <position name="chest_pitch" joint="chest_pitch" class="chest"/>
    <position name="chest_yaw" joint="chest_yaw" class="chest"/>
    <position name="neck_yaw" joint="neck_yaw" class="neck"/>
    <position name="neck_pitch" joint="neck_pitch" class="neck"/>
    <position name="left_shoulder_pitch" joint="left_shoulder_pitch" class="shoulder"/>
    <position name="left_shoulder_roll" joint="left_shoulder_roll" class="shoulder"/>
    <position name="left_shoulder_yaw" joint="left_shoulder_yaw" class="shoulder"/>
    <position name="left_elbow" joint="left_elbow" class="elbow"/>
    <position name="left_wrist_yaw" joint="left_wrist_yaw" class="wrist"/>
    <position name="left_wrist_pitch" joint="left_wrist_pitch" class="wrist"/>
    <position name="left_wrist_roll" joint="left_wrist_roll" class="wrist"/>
    <position name="left_finger" joint="left_finger" class="finger"/>
    <position name="right_shoulder_pitch" joint="right_shoulder_pitch" class="shoulder"/>
    <position name="right_shoulder_roll" joint="right_shoulder_roll" class="shoulder"/>
    <position name="right_shoulder_yaw" joint="right_shoulder_yaw" class="shoulder"/>
    <position name="right_elbow" joint="right_elbow" class="elbow"/>
    <position name="right_wrist_yaw" joint="right_wrist_yaw" class="wrist"/>
    <position name="right_wrist_pitch" joint="right_wrist_pitch" class="wrist"/>
    <position name="right_wrist_roll" joint="right_wrist_roll" class="wrist"/>
    <position name="right_finger" joint="right_finger" class="finger"/>
  </actuator>

  <sensor>
    <force name="left_sole_force" site="left_sole"/>
    <torque name="left_sole_torque" site="left_sole"/>
    <force name="right_sole_force" site="right_sole"/>
    <torque name="right_sole_torque" site="right_sole"/>
    <force name="left_wrist_force" site="left_wrist_ft"/>
    <torque name="left_wrist_torque" site="left_wrist_ft"/>
    <force name="right_wrist_force" site="right_wrist_ft"/>
    <torque name="right_wrist_torque" site="right_wrist_ft"/>
    <gyro name="imu_gyro" site="imu"/>
    <accelerometer name="imu_acc" site="imu"/>
    <framequat name="imu_quat" objtype="site" objname="imu"/>
  </sensor>
</mujoco>
