<launch>
  <!-- The emotion scorer. Can run on another machine of the same ROS graph
       (e.g. a GPU workstation); see docs/interfaces.md. -->
  <arg name="backend" default="minixception" doc="minixception (offline, default) | pyfeat (the paper's)"/>
  <arg name="n_frames" default="3" doc="camera frames averaged per score"/>
  <arg name="frame_timeout" default="5.0" doc="s to wait for fresh camera frames before a score request fails"/>
  <arg name="face_box" default="[]" doc="fixed [x, y, w, h] face box; [] = detect"/>
  <arg name="python" default="auto" doc="interpreter that runs scorer_node (its launch-prefix); auto: the py-feat venv's (tools/pyfeat_python.sh, made by tools/setup_pyfeat.sh) for backend pyfeat, the workspace's otherwise; none: the workspace's; or a path"/>

  <arg name="check" default="true" doc="true: before anything of this launch starts, refuse when a scorer_node already runs in its namespace (scripts/launch_check); false: not checked (a parent launch that checked)"/>
  <arg name="check_backend" default="true" doc="true: before anything of this launch starts, refuse when the scorer's interpreter lacks the backend's weights or packages; false: not checked"/>
  <arg name="ns" default="none" doc="a parent launch that includes this file under a group or include ns names it here, for the check (ROS_NAMESPACE and roslaunch's __ns:= are seen without it)"/>

  <!-- The interpreter that runs scorer_node, and that the check asks whether the backend loads. -->
  <arg name="prefix" value="$(eval ('bash ' + find('borfeo') + '/tools/pyfeat_python.sh' if backend == 'pyfeat' else 'none') if python == 'auto' else python)"/>
  <arg name="checked_nodes" value="$(eval 'scorer_node' if arg('check') else 'none')"/>
  <arg name="checked_backend" value="$(eval arg('backend') if arg('check_backend') else 'none')"/>
  <!-- roslaunch runs this command while it reads the file, before any node of it registers
       (a node that takes a running one's name replaces it); a refusal ends the launch here. -->
  <param if="$(eval arg('check') or arg('check_backend'))" name="borfeo/scorer_check" command="$(find borfeo)/scripts/launch_check --from-launch --ns $(arg ns) --nodes $(arg checked_nodes) --scorer $(arg checked_backend) --scorer-prefix '$(arg prefix)'"/>

  <node pkg="borfeo" type="scorer_node" name="scorer_node" output="screen" required="true"
        launch-prefix="$(eval '' if arg('prefix') == 'none' else arg('prefix'))">
    <param name="backend" value="$(arg backend)"/>
    <param name="n_frames" value="$(arg n_frames)"/>
    <param name="frame_timeout" value="$(arg frame_timeout)"/>
    <rosparam param="face_box" subst_value="true">$(arg face_box)</rosparam>
  </node>
</launch>
