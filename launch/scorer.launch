<launch>
  <!-- The emotion scorer. Can run on another machine of the same ROS graph
       (e.g. a GPU workstation); see the README. -->
  <arg name="backend" default="minixception" doc="minixception (offline, default) | pyfeat (the paper's)"/>
  <arg name="n_frames" default="3" doc="camera frames averaged per score"/>
  <arg name="frame_timeout" default="5.0" doc="s to wait for fresh camera frames before a score request fails"/>
  <arg name="face_box" default="[]" doc="fixed [x, y, w, h] face box; [] = detect"/>
  <arg name="python" default="auto" doc="interpreter that runs scorer_node (its launch-prefix); auto: the py-feat venv's (tools/pyfeat_python.sh, made by tools/setup_pyfeat.sh) for backend pyfeat, the workspace's otherwise; none: the workspace's; or a path"/>

  <node pkg="borfeo" type="scorer_node" name="scorer_node" output="screen" required="true"
        launch-prefix="$(eval ('bash ' + find('borfeo') + '/tools/pyfeat_python.sh' if backend == 'pyfeat' else '') if python == 'auto' else ('' if python == 'none' else python))">
    <param name="backend" value="$(arg backend)"/>
    <param name="n_frames" value="$(arg n_frames)"/>
    <param name="frame_timeout" value="$(arg frame_timeout)"/>
    <rosparam param="face_box" subst_value="true">$(arg face_box)</rosparam>
  </node>
</launch>
