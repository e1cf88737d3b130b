<launch>
  <!-- The live console of a run and the raters' page, for a running borfeo graph:
       roslaunch borfeo web.launch  (then open the URL it prints).
       optimize.launch web:=true includes it. -->
  <arg name="host" default="127.0.0.1" doc="address to bind: 127.0.0.1 = this machine only; 0.0.0.0 = the LAN, behind an access token"/>
  <arg name="port" default="8080" doc="TCP port of the console"/>
  <arg name="token" default="saved" doc="access token of a LAN bind: saved (the one kept in the runs root's web_token, made the first time: a tablet's URL works every day) | new (a new one every start) | the token itself (8 characters or more)"/>
  <arg name="camera_rate" default="4.0" doc="camera frames per second sent to the browsers (the pages update at most 4 times a second)"/>

  <node pkg="borfeo" type="web_node" name="web_node" output="screen">
    <param name="host" value="$(arg host)"/>
    <param name="port" value="$(arg port)"/>
    <param name="token" value="$(arg token)"/>
    <param name="camera_rate" value="$(arg camera_rate)"/>
  </node>
</launch>
