<launch>
  <!-- The simulated Nikola: stub controller + virtual camera, behind robot_bridge. -->
  <arg name="robot_file" default="config/nikola.yaml" doc="the robot description (axes, limits, safety rules); relative paths are taken from the borfeo package"/>
  <arg name="camera" default="true" doc="film the simulated face on camera/image_raw"/>
  <arg name="camera_rate" default="30" doc="frames/s of the simulated camera"/>
  <arg name="runs_root" default="$(env HOME)/borfeo_runs" doc="where run directories and the saved expression library are written"/>
  <arg name="move_duration" default="0" doc="s per move between poses; 0: the robot file's controller.move_duration (Nikola: 0.8 s, the published 0.5-1 s)"/>
  <arg name="plant" default="config/plants/pneumatic.yaml" doc="the plant file of the simulated face (lag, dead time, stiction, hysteresis, potentiometer scale; docs/simface.md); config/plants/ideal.yaml is the ideal actuator of earlier versions; relative paths are taken from the borfeo package"/>
  <arg name="commissioning" default="$(eval 'config/commissioning/sim_nikola.yaml' if arg('plant') == 'config/plants/pneumatic.yaml' else 'none')" doc="the bridge's commissioning file; the default plant's is shipped (config/commissioning/sim_nikola.yaml, made by rosrun borfeo commission --plant); another plant: none (readings taken in command units) or a file commissioned on it"/>
  <arg name="watchdog" default="0" doc="s without a command after which the simulated controller ramps the face to neutral by itself; 0: off"/>
  <arg name="diagnostics" default="true" doc="true: health_monitor publishes /diagnostics for the bridge, camera, scorer and optimizer (thresholds: config/diagnostics.yaml)"/>
  <arg name="check" default="true" doc="true: before anything of this launch starts, refuse when nodes of the names it starts already run in its namespace, or its robot file will not do (scripts/launch_check); false: not checked (a parent launch that checked)"/>
  <arg name="ns" default="none" doc="a parent launch that includes this file under a group or include ns names it here, for the check (ROS_NAMESPACE and roslaunch's __ns:= are seen without it)"/>

  <!-- The names this launch starts (the included files' too), for the check. -->
  <arg name="started" value="$(eval 'sim_nikola,robot_bridge' + (',health_monitor' if arg('diagnostics') else ''))"/>
  <!-- roslaunch runs this command while it reads the file, before any node of it registers
       (a node that takes a running one's name replaces it); a refusal ends the launch here. -->
  <param if="$(arg check)" name="borfeo/launch_check" command="$(find borfeo)/scripts/launch_check --from-launch --ns $(arg ns) --nodes $(arg started) --robot-file '$(arg robot_file)'"/>

  <param name="/borfeo/runs_root" value="$(arg runs_root)"/>

  <node pkg="borfeo" type="sim_nikola" name="sim_nikola" output="screen" required="true">
    <param name="robot_file" value="$(arg robot_file)"/>
    <param name="camera" value="$(arg camera)"/>
    <param name="camera_rate" value="$(arg camera_rate)"/>
    <param name="plant_file" value="$(arg plant)"/>
    <param name="watchdog" value="$(arg watchdog)"/>
  </node>

  <include file="$(find borfeo)/launch/bridge.launch">
    <arg name="robot_file" value="$(arg robot_file)"/>
    <arg name="move_duration" value="$(arg move_duration)"/>
    <arg name="diagnostics" value="$(arg diagnostics)"/>
    <arg name="camera" value="$(arg camera)"/>
    <arg name="commissioning" value="$(arg commissioning)"/>
    <arg name="controller_node" value="sim_nikola"/>
    <arg name="check" value="false"/>
  </include>
</launch>
