<!-- The sim node alone, with its parameters, started by `ros2 launch`:
       ros2 launch launch_scripts/sim.launch.xml landers:=1 mode:=real_time gravity:=-5.0
     It runs the `lander` binary built in this checkout (launch_scripts/setup.sh, then a
     release build with cargo); launch_ros passes the name, namespace and parameters as ROS
     arguments, which `lander sim` maps onto its flags (README, "ROS arguments"). Secured
     (SROS2), in the enclave `enclave`, when the environment turns security on:
       ROS_SECURITY_ENABLE=true ROS_SECURITY_KEYSTORE=$PWD/ks ros2 launch launch_scripts/sim.launch.xml -->
<launch>
  <arg name="landers" default="1" description="landers in this sim process"/>
  <arg name="mode" default="lock_step" description="lock_step or real_time"/>
  <arg name="continuous" default="false" description="two continuous throttles instead of four actions"/>
  <arg name="gravity" default="-10.0" description="gravity in m/s^2, in (-12, 0)"/>
  <arg name="enable_wind" default="false" description="wind and turbulence"/>
  <arg name="wind_power" default="15.0" description="wind strength, at least 0"/>
  <arg name="turbulence_power" default="1.5" description="turbulence strength, at least 0"/>
  <arg name="seed" default="0" description="seed of the first episode"/>
  <arg name="enclave" default="/lander/sim" description="the SROS2 enclave (with ROS_SECURITY_ENABLE=true)"/>
  <node exec="$(dirname)/../target/release/lander" name="sim" namespace="lander"
        args="sim --landers $(var landers)" ros_args="--enclave $(var enclave)" output="screen">
    <param name="mode" value="$(var mode)"/>
    <param name="continuous" value="$(var continuous)"/>
    <param name="gravity" value="$(var gravity)"/>
    <param name="enable_wind" value="$(var enable_wind)"/>
    <param name="wind_power" value="$(var wind_power)"/>
    <param name="turbulence_power" value="$(var turbulence_power)"/>
    <param name="seed" value="$(var seed)"/>
  </node>
</launch>
