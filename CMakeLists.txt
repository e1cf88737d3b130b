cmake_minimum_required(VERSION 3.0.2)
project(borfeo)

find_package(catkin REQUIRED COMPONENTS
  actionlib_msgs
  message_generation
  sensor_msgs
  std_msgs
)

catkin_python_setup()

add_message_files(FILES
  ActuatorCommand.msg
  ActuatorState.msg
  ComparisonRequest.msg
  EmotionScores.msg
  RatingRequest.msg
  RunState.msg
  Trial.msg
)
add_service_files(FILES
  FaceLease.srv
  LockFaceBox.srv
  ScoreImage.srv
  SetExpression.srv
  SubmitComparison.srv
  SubmitRating.srv
)
add_action_files(FILES
  Optimize.action
)
generate_messages(DEPENDENCIES actionlib_msgs sensor_msgs std_msgs)

catkin_package(CATKIN_DEPENDS actionlib_msgs message_runtime sensor_msgs std_msgs)

# Nodes and tools; in devel space catkin writes relays that run them with
# PYTHON_EXECUTABLE (the venv's interpreter).
catkin_install_python(PROGRAMS
  nodes/camera_node
  nodes/health_monitor
  nodes/optimizer_node
  nodes/robot_bridge
  nodes/run_recorder
  nodes/scorer_node
  nodes/sim_nikola
  nodes/web_node
  scripts/analyze_ratings
  scripts/calibrate_face
  scripts/commission
  scripts/expressions
  scripts/export_stimuli
  scripts/fit_human_model
  scripts/launch_check
  scripts/machine_rating
  scripts/make_face_twin
  scripts/rating_study
  scripts/render_prototypes
  scripts/report
  scripts/self_model
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

install(DIRECTORY config data launch
  DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
# scorer.launch's launch-prefix for backend:=pyfeat (bash $(find borfeo)/tools/pyfeat_python.sh).
install(FILES tools/pyfeat_python.sh
  DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION}/tools)

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  find_package(roslaunch REQUIRED)

  # Every launch file must parse and name existing packages and nodes.
  roslaunch_add_file_check(launch)

  # The ROS-free core, with pytest (catkin 0.8 has no pytest macro), two tests at a time.
  catkin_run_tests_target("pytest" "core" "pytest-core.xml"
    COMMAND "${PYTHON_EXECUTABLE} -m pytest ${PROJECT_SOURCE_DIR}/test/unit -n 2 -p no:cacheprovider --junitxml=${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/pytest-core.xml"
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})

  # The wiring, against a real roscore.
  file(GLOB BORFEO_ROSTESTS ${PROJECT_SOURCE_DIR}/test/rostest/*.test)
  foreach(T ${BORFEO_ROSTESTS})
    add_rostest(${T})
  endforeach()
endif()
