<mujoco model="js10">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="0.001" gravity="0 0 -9.81" integrator="implicitfast" cone="elliptic"/>
  <visual><global offwidth="1280" offheight="960"/><quality shadowsize="2048"/></visual>
  <worldbody>
    <light name="sun" pos="1 -1 3" dir="-0.3 0.3 -1" directional="true"/>
    <geom name="floor" type="box" size="3 3 0.05" pos="0 0 -0.05" rgba="0.85 0.87 0.9 1" contype="0" conaffinity="1"/>
    <geom name="pedestal" type="cylinder" fromto="0 0 0 0 0 0.37" size="0.16" rgba="0.3 0.3 0.32 1" contype="0" conaffinity="1"/>
        <body name="link1" pos="0 -0 0.48999999999999999" quat="1 0 0 0">
            <inertial pos="0 0 0" mass="1.0000000000000001e-09" diaginertia="0.17499999999999999 0.17499999999999999 0.34999999999999998"/>
            <joint name="joint1" type="hinge" axis="0 0 1" range="-2.9670597283903604 2.9670597283903604" margin="0.001" armature="1.1399999999999999" damping="0" frictionloss="0"/>
            <geom name="link1_turret" type="capsule" fromto="0 0 -0.12 0 0 0.02" size="0.12" rgba="0.25 0.25 0.28 1" contype="1" conaffinity="0" group="1"/>
            <geom name="link1_shoulder" type="capsule" fromto="0 0 0 0.1 0 0" size="0.09" rgba="0.95 0.55 0.10 1" contype="1" conaffinity="0" group="1"/>
            <body name="link2" pos="0.10000000000000001 0 0" quat="0.70710678118654757 -0.70710678118654746 0 0">
                <inertial pos="0.068000000000000005 0.0060000000000000001 -0.016" mass="17.399999999999999" diaginertia="0.13 0.52400000000000002 0.53900000000000003"/>
                <joint name="joint2" type="hinge" axis="0 0 1" range="-3.3161255787892263 0.78539816339744828" margin="0.001" armature="4.71" damping="0" frictionloss="0"/>
                <geom name="link2_upper_arm" type="capsule" fromto="0 0 0 0.65 0 0" size="0.075" rgba="0.95 0.55 0.10 1" contype="1" conaffinity="0" group="1"/>
                <body name="link3" pos="0.65000000000000002 -0 0" quat="1 0 0 0">
                    <inertial pos="0 -0.070000000000000007 0.014" mass="4.7999999999999998" diaginertia="0.066000000000000003 0.012500000000000001 0.066000000000000003"/>
                    <joint name="joint3" type="hinge" axis="0 0 1" range="-0.78539816339744828 3.9269908169872414" margin="0.001" armature="0.82699999999999996" damping="0" frictionloss="0"/>
                    <geom name="link3_elbow" type="capsule" fromto="0 0 -0.06 0 0 0.06" size="0.07" rgba="0.25 0.25 0.28 1" contype="1" conaffinity="0" group="1"/>
                    <geom name="link3_forearm" type="capsule" fromto="0 0 0 0 -0.48 0" size="0.055" rgba="0.95 0.55 0.10 1" contype="1" conaffinity="0" group="1"/>
                    <body name="link4" pos="0 -0.59999999999999998 3.6739403974420595e-17" quat="0.70710678118654757 0.70710678118654746 0 0">
                        <inertial pos="0 0 -0.019" mass="0.81999999999999995" diaginertia="0.0018 0.0018 0.0012999999999999999"/>
                        <joint name="joint4" type="hinge" axis="0 0 1" range="-3.3161255787892263 3.3161255787892263" margin="0.001" armature="0.20000000000000001" damping="0" frictionloss="0"/>
                        <geom name="link4_wrist" type="capsule" fromto="0 0 0.1 0 0 0.02" size="0.05" rgba="0.95 0.55 0.10 1" contype="1" conaffinity="0" group="1"/>
                        <body name="link5" pos="0 0 0" quat="0.70710678118654757 -0.70710678118654746 0 0">
                            <inertial pos="0 0 0" mass="0.34000000000000002" diaginertia="0.00029999999999999997 0.00029999999999999997 0.00040000000000000002"/>
                            <joint name="joint5" type="hinge" axis="0 0 1" range="-2.1816615649929121 2.1816615649929121" margin="0.001" armature="0.17899999999999999" damping="0" frictionloss="0"/>
                            <geom name="link5_wrist" type="capsule" fromto="0 0 -0.045 0 0 0.045" size="0.045" rgba="0.25 0.25 0.28 1" contype="1" conaffinity="0" group="1"/>
                            <body name="link6" pos="0 -0.125 7.6540424946709575e-18" quat="0.70710678118654757 0.70710678118654746 0 0">
                                <inertial pos="0 0 -0.092999999999999999" mass="0.089999999999999997" diaginertia="0.00014999999999999999 0.00014999999999999999 4.0000000000000003e-05"/>
                                <joint name="joint6" type="hinge" axis="0 0 1" range="-6.2831853071795862 6.2831853071795862" margin="0.001" armature="0.193" damping="0" frictionloss="0"/>
                                <geom name="link6_flange" type="cylinder" fromto="0 0 -0.05 0 0 0" size="0.04" rgba="0.25 0.25 0.28 1" contype="1" conaffinity="0" group="1"/>
                                <site name="flange" pos="0 0 0" size="0.008" rgba="1 1 0 1"/>

        <body name="ft_sensor_body" pos="0 0 0">
          <inertial pos="0 0 0.017500000000000002" mass="0.25" diaginertia="5.7161458333333333e-05 5.7161458333333333e-05 6.3281249999999997e-05"/>
          <geom name="ft_sensor_geom" type="cylinder" fromto="0 0 0 0 0 0.035000000000000003" size="0.022499999999999999" rgba="0.6 0.6 0.65 1" contype="1" conaffinity="0" group="1"/>
          <body name="tool" pos="0 0 0.035000000000000003">
            <inertial pos="0 0 0.063" mass="0.45000000000000001" diaginertia="0.00059049 0.00059049 6.318e-05"/>
            <site name="ft_sensor" pos="0 0 0" size="0.01" rgba="0 0.8 0 0.5"/>
            <geom name="tool_shaft" type="capsule" fromto="0 0 0.01 0 0 0.080000000000000002" size="0.017999999999999999" rgba="0.8 0.8 0.82 1" contype="1" conaffinity="0" group="1"/>
            <geom name="tool_pad" type="sphere" pos="0 0 0.10500000000000001" size="0.014999999999999999" rgba="0.2 0.4 0.9 1" condim="3" contype="1" conaffinity="0" group="1"/>
            <site name="tool_tip" pos="0 0 0.12" size="0.006" rgba="1 0 0 1"/>
            <site name="pad_center" pos="0 0 0.10500000000000001" size="0.004" rgba="1 0.5 0 1"/>
            
          </body>
        </body>                            </body>
                        </body>
                    </body>
                </body>
            </body>
        </body>

  </worldbody>
  <contact>
    <exclude body1="world" body2="link1"/>
  </contact>
  <actuator>
    <motor name="motor1" joint="joint1" gear="1" ctrllimited="true" ctrlrange="-250 250"/>
    <motor name="motor2" joint="joint2" gear="1" ctrllimited="true" ctrlrange="-400 400"/>
    <motor name="motor3" joint="joint3" gear="1" ctrllimited="true" ctrlrange="-200 200"/>
    <motor name="motor4" joint="joint4" gear="1" ctrllimited="true" ctrlrange="-60 60"/>
    <motor name="motor5" joint="joint5" gear="1" ctrllimited="true" ctrlrange="-60 60"/>
    <motor name="motor6" joint="joint6" gear="1" ctrllimited="true" ctrlrange="-40 40"/>
  </actuator>
  <sensor>
    <force name="ft_force" site="ft_sensor"/>
    <torque name="ft_torque" site="ft_sensor"/>
  </sensor>
</mujoco>
