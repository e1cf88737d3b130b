<launch>
  <!-- The whole job: roslaunch borfeo optimize.launch emotion:=sadness
       (or mode:=babble n_trials:=200: no emotion, trials for every emotion's later runs).
       The launch ends when the run ends. -->
  <arg name="mode" default="optimize" doc="optimize: a run for emotion (or goals); babble: no emotion, the six prototypes, then babble_space_filling seeded Sobol points over the space, then each of the six emotions searched in turn by the launch's optimizer told every trial; every trial's seven scores kept for a later run's prior:=auto and rosrun borfeo self_model, nothing saved to the expression library (docs/self_model.md)"/>
  <arg name="babble_space_filling" default="24" doc="mode babble: Sobol trials after the prototypes before the search (the launch's optimizer of each emotion in turn, told every trial); n_trials or more: the whole run space-filling"/>
  <arg name="emotion" default="none" doc="anger | disgust | fear | happiness | sadness | surprise | neutral; none: wait for actionlib goals on /borfeo/optimize"/>
  <arg name="n_trials" default="100" doc="trials per run, the initial ones included (100, as in the paper)"/>
  <arg name="n_initial" default="7" doc="space-filling (Latin hypercube) trials before the GP guides the search, after the prototype (the paper: 10; docs/benchmarks.md)"/>
  <arg name="seed" default="0" doc="random seed of the optimizer (same seed, same proposals)"/>
  <arg name="sim" default="true" doc="true: the simulated Nikola and its camera; false: the real controller and camera_node"/>
  <arg name="backend" default="minixception" doc="emotion scorer: minixception (offline, default) | pyfeat (the paper's ResMaskNet, in the py-feat venv)"/>
  <arg name="python" default="auto" doc="interpreter of scorer_node; auto: the py-feat venv's for backend pyfeat (see scorer.launch)"/>
  <arg name="runs_root" default="$(env HOME)/borfeo_runs" doc="where run directories and the saved expression library are written"/>
  <arg name="resume" default="none" doc="a run directory under runs_root to continue with its own settings (a launch argument that disagrees is an error); none: a new run"/>
  <arg name="extend_to" default="0" doc="with resume: lengthen the run to this many trials (0: as it was planned)"/>
  <arg name="save" default="better" doc="the expression library: better (a finished run whose best beats the saved entry, same scorer and objective) | always | never"/>
  <arg name="space" default="symmetric" doc="symmetric (the paper's) | asymmetric"/>
  <arg name="objective" default="target" doc="target | normalized | margin (machine scores); mix (a weighted blend of emotions, see mix) | imitate (a profile of seven scores, see profile); human (people rate each trial on the console's /rate page) | blend (machine and human mixed by human_weight) | human_model (the rating a model fitted on a study predicts, see human_model); preference (people choose which of two faces, the new trial and an earlier one, looks more so, on the console's /compare page) | preference_blend (that with the machine score, mixed by preference_weight)"/>
  <arg name="mix" default="none" doc="objective mix: EMOTION:WEIGHT,... (e.g. happiness:0.6,surprise:0.4), positive weights scaled to sum to 1; the run's emotion is the highest-weighted one (leave emotion out); none: no mix"/>
  <arg name="profile" default="none" doc="objective imitate: seven scores anger,disgust,fear,happiness,sadness,surprise,neutral of a person's photo as this scorer scores it; the objective is 1 - their total variation distance to the face's; none: no profile"/>
  <arg name="photo" default="none" doc="objective imitate: a person's photo (PNG, JPEG; an absolute path: roslaunch starts the node in ~/.ros) whose seven scores, as this run's scorer scores it before anything moves, are the profile (not with profile); run.yaml keeps the photo and its profile, a resume the stored profile; none: no photo"/>
  <arg name="human_model" default="none" doc="objective human_model: the model file of rosrun borfeo fit_human_model (made for this scorer); none: no model"/>
  <arg name="human_objective" default="target" doc="objective human/blend: target | normalized | margin of the rated emotions (normalized and margin need rate_all_emotions)"/>
  <arg name="human_weight" default="0.5" doc="objective blend: weight of the mean rating, mapped (r - 1) / 6, against the machine score"/>
  <arg name="preference_partner" default="eubo" doc="objective preference/preference_blend: the earlier trial a new one is compared with: eubo (the one of the highest expected utility of the better of the two) | incumbent (the best so far)"/>
  <arg name="preference_weight" default="0.5" doc="objective preference_blend: w in (1 - w) * machine score + w * Phi(utility)"/>
  <arg name="min_raters" default="1" doc="objective human/blend/preference/preference_blend: raters per trial (or pair) before the face moves on"/>
  <arg name="rating_timeout" default="0" doc="objective human/blend/preference/preference_blend: s to wait for min_raters (0: wait); a timeout is a failed trial, not told to the model"/>
  <arg name="rate_all_emotions" default="false" doc="objective human/blend: raters rate all seven emotions, not only the target"/>
  <arg name="web" default="false" doc="true: start the live web console (web.launch) beside the run"/>
  <arg name="web_host" default="127.0.0.1" doc="web:=true: address to bind (0.0.0.0: the LAN, behind a printed access token)"/>
  <arg name="web_port" default="8080" doc="web:=true: the console's TCP port"/>
  <arg name="web_token" default="saved" doc="web:=true, a LAN bind: the access token; saved: the one kept in runs_root/web_token (made the first time), so a tablet's URL works every day; new: a new one every launch"/>
  <arg name="settle" default="0.5" doc="s to wait after the face arrives, before scoring"/>
  <arg name="n_frames" default="3" doc="camera frames averaged per score"/>
  <arg name="kappa" default="1.96" doc="GP-UCB exploration weight (larger: explore more)"/>
  <arg name="kappa_exploit" default="0.5" doc="GP-UCB's kappa for every other proposal after kappa_exploit_from observations: a refining step between exploring ones (docs/benchmarks.md)"/>
  <arg name="kappa_exploit_from" default="30" doc="observations after which every other proposal takes kappa_exploit (0: kappa throughout, the paper's)"/>
  <arg name="thompson_every" default="3" doc="every k-th exploring proposal is a Thompson draw of the GP instead of GP-UCB's maximum, which tries actuators mid-range (sadness's better faces need one there); 0: GP-UCB throughout, the paper's (docs/benchmarks.md)"/>
  <arg name="gp_restarts" default="0" doc="extra starts of the GP kernel fit (2: skopt's own; ~0.4 s more per trial at 100 trials, during the return to neutral)"/>
  <arg name="gp_prior" default="dim_scaled" doc="dim_scaled: the GP fitted by MAP with length-scale and noise priors for the first gp_prior_until trials (docs/benchmarks.md); none: maximum likelihood throughout (the paper's)"/>
  <arg name="objective_warp" default="auto" doc="logit: the GP models the logit of the objective on its 0..1 (margin: -1..1) range, so faces that all score near 0 still differ (docs/benchmarks.md); none: the objective itself (the paper's); auto: logit for the scorer's objectives, none for people's ratings"/>
  <arg name="confirm_top" default="3" doc="the last trials of the budget re-film this many best candidates by the model's mean; the best re-filmed is the run's best (0: the best single observed trial)"/>
  <arg name="prior" default="auto" doc="warm start: auto (every run under runs_root of this robot file, space, scorer and face lock, of any emotion: each trial valued for this run from its scores; a cold start when there is none) | none (a cold start) | earlier run directories (comma separated, each must match); see warm_start"/>
  <arg name="warm_start" default="prior_mean" doc="how a run starts from the earlier trials (prior): prior_mean (a self-model of their seven scores is the model's prior mean, the model told the run's own trials; docs/self_model.md) | told (told to the model first); the rated objectives are always told"/>
  <arg name="prior_max_trials" default="300" doc="the most earlier trials told to the model: the best half for this run's objective, the rest spread over the space (a fit's cost grows with their cube: docs/benchmarks.md); 0: all of them"/>
  <arg name="prior_check_after" default="5" doc="after this many of the run's own trials their objectives are tested against what the earlier trials predicted; a face that changed since drops them and the run goes on as from a cold start (0: never tested)"/>
  <arg name="face_lock" default="auto" doc="lock the face box found at neutral for the run (no face lost to the detector at extreme poses; every frame checked against neutral): on | off | auto (on when the robot file's head axes are all fixed)"/>
  <arg name="robot_file" default="config/nikola.yaml" doc="the robot description (axes, limits, safety rules); relative paths are taken from the borfeo package"/>
  <arg name="move_duration" default="0" doc="s per move between poses; 0: the robot file's controller.move_duration (Nikola: 0.8 s, the published 0.5-1 s)"/>
  <arg name="camera_device" default="0" doc="real robot only: V4L2 device index or path"/>
  <arg name="camera_info_url" default="none" doc="real robot only: the camera's calibration (file:///abs/path.yaml, package://pkg/path.yaml); none: a fixed pinhole model"/>
  <arg name="diagnostics" default="true" doc="true: health_monitor publishes /diagnostics for the bridge, camera, scorer and optimizer (thresholds: config/diagnostics.yaml)"/>
  <arg name="record" default="false" doc="true: rosbag records the run (commands, states, scores, trials, the camera at record_camera_rate) into its run directory as run.bag"/>
  <arg name="record_camera_rate" default="1" doc="with record: camera frames per second kept in the bag (topic_tools throttle)"/>
  <arg name="plant" default="config/plants/pneumatic.yaml" doc="sim only: the plant file of the simulated face (docs/simface.md); config/plants/ideal.yaml: the ideal actuator, fast and exact (the bridge then takes readings in command units)"/>
  <arg name="check" default="true" doc="true: before anything of this launch starts, refuse when nodes of the names it starts already run in its namespace (a run, its bridge), or the runs root, robot file, camera, web port or scorer will not do (scripts/launch_check); false: not checked"/>
  <arg name="ns" default="none" doc="a parent launch that includes this file under a group or include ns names it here, for the check (ROS_NAMESPACE and roslaunch's __ns:= are seen without it)"/>

  <!-- The names this launch starts (the included files' too), for the check. -->
  <arg name="started" value="$(eval ','.join(['sim_nikola' if arg('sim') else 'camera_node', 'robot_bridge'] + (['health_monitor'] if arg('diagnostics') else []) + ['scorer_node'] + (['record_camera_throttle', 'run_recorder'] if arg('record') else []) + ['optimizer_node'] + (['web_node'] if arg('web') else [])))"/>
  <arg name="checked_camera" value="$(eval 'none' if arg('sim') else str(arg('camera_device')))"/>
  <arg name="checked_web" value="$(eval '%s:%s' % (arg('web_host'), arg('web_port')) if arg('web') else 'none')"/>
  <!-- roslaunch runs this command while it reads the file, before any node of it registers
       (a node that takes a running one's name replaces it); a refusal ends the launch here. -->
  <param if="$(arg check)" name="borfeo/launch_check" command="$(find borfeo)/scripts/launch_check --from-launch --ns $(arg ns) --nodes $(arg started) --runs-root '$(arg runs_root)' --robot-file '$(arg robot_file)' --camera '$(arg checked_camera)' --web $(arg checked_web)"/>

  <param name="/borfeo/runs_root" value="$(arg runs_root)"/>

  <!-- health_monitor comes with the bridge (bridge.launch, included by sim.launch and robot.launch). -->
  <include if="$(arg sim)" file="$(find borfeo)/launch/sim.launch">
    <arg name="robot_file" value="$(arg robot_file)"/>
    <arg name="runs_root" value="$(arg runs_root)"/>
    <arg name="move_duration" value="$(arg move_duration)"/>
    <arg name="diagnostics" value="$(arg diagnostics)"/>
    <arg name="plant" value="$(arg plant)"/>
    <arg name="check" value="false"/>
  </include>
  <include unless="$(arg sim)" file="$(find borfeo)/launch/robot.launch">
    <arg name="robot_file" value="$(arg robot_file)"/>
    <arg name="move_duration" value="$(arg move_duration)"/>
    <arg name="device" value="$(arg camera_device)"/>
    <arg name="camera_info_url" value="$(arg camera_info_url)"/>
    <arg name="diagnostics" value="$(arg diagnostics)"/>
    <arg name="check" value="false"/>
  </include>

  <include file="$(find borfeo)/launch/scorer.launch">
    <arg name="backend" value="$(arg backend)"/>
    <arg name="python" value="$(arg python)"/>
    <arg name="n_frames" value="$(arg n_frames)"/>
    <arg name="check" value="false"/>
    <arg name="check_backend" value="$(arg check)"/>
  </include>

  <!-- record:=true: the bag starts in <runs_root>/bags/ and is moved to <run dir>/run.bag when the run ends. -->
  <group if="$(arg record)">
    <node pkg="topic_tools" type="throttle" name="record_camera_throttle"
          args="messages camera/image_raw $(arg record_camera_rate) borfeo/record/image_raw"/>
    <node pkg="borfeo" type="run_recorder" name="run_recorder" output="screen">
      <param name="emotion" value="$(eval 'babble' if arg('mode') == 'babble' else '' if arg('emotion') in ('none', '') else arg('emotion'))"/>
      <param name="resume" value="$(eval '' if arg('resume') in ('none', '') else arg('resume'))"/>
      <rosparam param="topics">[/borfeo/record/image_raw, /camera/camera_info, /borfeo/command, /borfeo/actuator_state,
        /borfeo/scores, /borfeo/trials, /rc/command, /rc/return, /borfeo/optimize/goal, /borfeo/optimize/result, /rosout]</rosparam>
    </node>
  </group>

  <node pkg="borfeo" type="optimizer_node" name="optimizer_node" output="screen" required="true">
    <param name="mode" value="$(arg mode)"/>
    <param name="babble_space_filling" value="$(arg babble_space_filling)"/>
    <param name="emotion" value="$(eval '' if arg('emotion') in ('none', '') else arg('emotion'))"/>
    <param name="n_trials" value="$(arg n_trials)"/>
    <param name="n_initial" value="$(arg n_initial)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="resume" value="$(eval '' if arg('resume') in ('none', '') else arg('resume'))"/>
    <param name="extend_to" value="$(arg extend_to)"/>
    <param name="save" value="$(arg save)"/>
    <param name="space" value="$(arg space)"/>
    <param name="objective" value="$(arg objective)"/>
    <param name="mix" value="$(eval '' if arg('mix') in ('none', '') else arg('mix'))"/>
    <param name="profile" value="$(eval '' if arg('profile') in ('none', '') else arg('profile'))"/>
    <param name="photo" value="$(eval '' if arg('photo') in ('none', '') else arg('photo'))"/>
    <param name="settle" value="$(arg settle)"/>
    <param name="n_frames" value="$(arg n_frames)"/>
    <param name="kappa" value="$(arg kappa)"/>
    <param name="kappa_exploit" value="$(arg kappa_exploit)"/>
    <param name="kappa_exploit_from" value="$(arg kappa_exploit_from)"/>
    <param name="thompson_every" value="$(arg thompson_every)"/>
    <param name="gp_restarts" value="$(arg gp_restarts)"/>
    <param name="gp_prior" value="$(arg gp_prior)"/>
    <param name="objective_warp" value="$(arg objective_warp)"/>
    <param name="confirm_top" value="$(arg confirm_top)"/>
    <param name="prior" value="$(arg prior)"/>
    <param name="warm_start" value="$(arg warm_start)"/>
    <param name="prior_max_trials" value="$(arg prior_max_trials)"/>
    <param name="prior_check_after" value="$(arg prior_check_after)"/>
    <param name="face_lock" value="$(arg face_lock)"/>
    <param name="robot_file" value="$(arg robot_file)"/>
    <param name="human_objective" value="$(arg human_objective)"/>
    <param name="human_weight" value="$(arg human_weight)"/>
    <param name="human_model" value="$(eval '' if arg('human_model') in ('none', '') else arg('human_model'))"/>
    <param name="preference_partner" value="$(arg preference_partner)"/>
    <param name="preference_weight" value="$(arg preference_weight)"/>
    <param name="min_raters" value="$(arg min_raters)"/>
    <param name="rating_timeout" value="$(arg rating_timeout)"/>
    <param name="rate_all_emotions" value="$(arg rate_all_emotions)"/>
    <!-- web:=true: a one-run launch stays up after the run, so the console shows how it ended. -->
    <param name="stay_after_run" value="$(arg web)"/>
  </node>

  <include if="$(arg web)" file="$(find borfeo)/launch/web.launch">
    <arg name="host" value="$(arg web_host)"/>
    <arg name="port" value="$(arg web_port)"/>
    <arg name="token" value="$(arg web_token)"/>
  </include>
</launch>
