<launch>
  <!-- Next to the real robot: the safety gate to its controller and the webcam. -->
  <arg name="robot_file" default="config/nikola.yaml" doc="the robot description (axes, limits, safety rules); relative paths are taken from the borfeo package"/>
  <arg name="device" default="0" doc="V4L2 device index or path, or a video file / image folder to replay"/>
  <arg name="width" default="640" doc="requested frame width, px"/>
  <arg name="height" default="480" doc="requested frame height, px"/>
  <arg name="fps" default="30" doc="requested frame rate (replayed footage is paced at it)"/>
  <arg name="camera_info_url" default="none" doc="the camera's calibration, camera_info_manager style (file:///abs/path.yaml, package://pkg/path.yaml, ${NAME} = camera_name); none: a fixed pinhole model (fx = image width)"/>
  <arg name="camera_name" default="camera" doc="the camera's name (${NAME} in camera_info_url)"/>
  <arg name="idle_timeout" default="0" doc="s without commands before returning to neutral (0: never)"/>
  <arg name="move_duration" default="0" doc="s per move between poses; 0: the robot file's controller.move_duration (Nikola: 0.8 s, the published 0.5-1 s)"/>
  <arg name="commissioning" default="auto" doc="the bridge's commissioning file (rosrun borfeo commission writes runs_root/commissioning/ROBOT.yaml, which auto takes); none: readings taken in command units"/>
  <arg name="controller_node" default="any" doc="the controller's node name: readings from any other node are a fault; any: whoever publishes, a second node publishing readings is"/>
  <arg name="diagnostics" default="true" doc="true: health_monitor publishes /diagnostics for the bridge, camera, scorer and optimizer (thresholds: config/diagnostics.yaml)"/>
  <arg name="check" default="true" doc="true: before anything of this launch starts, refuse when nodes of the names it starts already run in its namespace, or its robot file or camera source will not do (scripts/launch_check); false: not checked (a parent launch that checked)"/>
  <arg name="ns" default="none" doc="a parent launch that includes this file under a group or include ns names it here, for the check (ROS_NAMESPACE and roslaunch's __ns:= are seen without it)"/>

  <!-- The names this launch starts (the included files' too), for the check. -->
  <arg name="started" value="$(eval 'robot_bridge,camera_node' + (',health_monitor' if arg('diagnostics') else ''))"/>
  <!-- roslaunch runs this command while it reads the file, before any node of it registers
       (a node that takes a running one's name replaces it); a refusal ends the launch here. -->
  <param if="$(arg check)" name="borfeo/launch_check" command="$(find borfeo)/scripts/launch_check --from-launch --ns $(arg ns) --nodes $(arg started) --robot-file '$(arg robot_file)' --camera '$(arg device)'"/>

  <include file="$(find borfeo)/launch/bridge.launch">
    <arg name="robot_file" value="$(arg robot_file)"/>
    <arg name="move_duration" value="$(arg move_duration)"/>
    <arg name="idle_timeout" value="$(arg idle_timeout)"/>
    <arg name="diagnostics" value="$(arg diagnostics)"/>
    <arg name="camera" value="true"/>
    <arg name="commissioning" value="$(arg commissioning)"/>
    <arg name="controller_node" value="$(arg controller_node)"/>
    <arg name="check" value="false"/>
  </include>

  <node pkg="borfeo" type="camera_node" name="camera_node" output="screen" required="true">
    <param name="source" value="$(arg device)"/>
    <param name="width" value="$(arg width)"/>
    <param name="height" value="$(arg height)"/>
    <param name="fps" value="$(arg fps)"/>
    <param name="camera_info_url" value="$(eval '' if arg('camera_info_url') in ('none', '') else arg('camera_info_url'))"/>
    <param name="camera_name" value="$(arg camera_name)"/>
  </node>
</launch>
