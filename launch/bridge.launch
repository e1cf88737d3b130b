<launch>
  <!-- robot_bridge alone: the safety gate in front of the robot's controller. -->
  <arg name="robot_file" default="config/nikola.yaml" doc="the robot description (axes, limits, safety rules); relative paths are taken from the borfeo package"/>
  <arg name="move_duration" default="0" doc="s per move between poses; 0: the robot file's controller.move_duration (Nikola: 0.8 s, the published 0.5-1 s)"/>
  <arg name="idle_timeout" default="0" doc="s without commands before returning to neutral (0: never)"/>
  <arg name="diagnostics" default="true" doc="true: health_monitor publishes /diagnostics for the bridge (and the camera, scorer and optimizer when they run; thresholds: config/diagnostics.yaml)"/>
  <arg name="commissioning" default="auto" doc="the commissioning file (rosrun borfeo commission): readings in command units, per-axis tolerances, the lag model; auto: runs_root/commissioning/ROBOT.yaml if there is one; none: readings taken in command units"/>
  <arg name="on_start" default="neutral" doc="once the readings locate the face at start: neutral ramps it there, hold keeps it where it is"/>
  <arg name="controller_node" default="any" doc="the controller's node name: readings from any other node are a fault; any: whoever publishes, a second node publishing readings is"/>
  <arg name="camera" default="false" doc="a camera runs beside the bridge (robot.launch, sim.launch camera:=true): /diagnostics reports no frames as an error; false: says no camera is in this launch, at OK"/>
  <arg name="check" default="true" doc="true: before anything of this launch starts, refuse when nodes of the names it starts already run in its namespace, or its robot file will not do (scripts/launch_check); false: not checked (a parent launch that checked)"/>
  <arg name="ns" default="none" doc="a parent launch that includes this file under a group or include ns names it here, for the check (ROS_NAMESPACE and roslaunch's __ns:= are seen without it)"/>

  <!-- The names this launch starts (the included files' too), for the check. -->
  <arg name="started" value="$(eval 'robot_bridge' + (',health_monitor' if arg('diagnostics') else ''))"/>
  <!-- roslaunch runs this command while it reads the file, before any node of it registers
       (a node that takes a running one's name replaces it); a refusal ends the launch here. -->
  <param if="$(arg check)" name="borfeo/launch_check" command="$(find borfeo)/scripts/launch_check --from-launch --ns $(arg ns) --nodes $(arg started) --robot-file '$(arg robot_file)'"/>

  <node pkg="borfeo" type="robot_bridge" name="robot_bridge" output="screen" required="true">
    <param name="robot_file" value="$(arg robot_file)"/>
    <param name="move_duration" value="$(arg move_duration)"/>
    <param name="idle_timeout" value="$(arg idle_timeout)"/>
    <param name="commissioning" value="$(arg commissioning)"/>
    <param name="on_start" value="$(arg on_start)"/>
    <param name="controller_node" value="$(arg controller_node)"/>
  </node>

  <!-- Here, not in optimize.launch: a bridge moved by a lab's own nodes, with no
       optimizer, has diagnostics too (optimize.launch includes this file once). -->
  <node if="$(arg diagnostics)" pkg="borfeo" type="health_monitor" name="health_monitor">
    <param name="robot_file" value="$(arg robot_file)"/>
    <param name="camera" value="$(arg camera)"/>
  </node>
</launch>
