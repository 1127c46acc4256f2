find_package(nlohmann_json 3 REQUIRED)

# Dataset manifests (shared format), the offline protocol, the open-ended simulated teacher
# with its in-process agent, mOSD's labelled scenes, and the tools' flags for the settings they
# share with orthonetd (eval_flags.cpp): used by orthonet-eval, orthonet-bench and the accuracy
# tests. Core (and PCL's reader) only.
add_library(orthonet_evaluation
  manifest.cpp offline_evaluation.cpp classifier_evaluation.cpp open_ended_protocol.cpp
  memory_agent.cpp sensor_variants.cpp labelled_scene.cpp eval_flags.cpp auroc.cpp)
target_include_directories(orthonet_evaluation PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(orthonet_evaluation PUBLIC orthonet_core orthonet_classifier
  PRIVATE orthonet_warnings Threads::Threads ${PCL_LIBRARIES})
# PCL reads mOSD's labelled PCD files (labelled_scene.cpp); its headers stay private.
target_include_directories(orthonet_evaluation SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(orthonet_evaluation PRIVATE ${PCL_DEFINITIONS})

# What the evaluation sends a live orthonetd, through the client library: the open-ended agent,
# and clouds and a moving camera's frames as messages (daemon_requests.cpp, also for the tracks
# tests).
add_library(orthonet_daemon_agent daemon_agent.cpp daemon_requests.cpp)
target_include_directories(orthonet_daemon_agent PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(orthonet_daemon_agent
  PUBLIC orthonet_evaluation orthonet_client PRIVATE orthonet_warnings)

add_executable(orthonet-eval main.cpp offline_command.cpp open_ended_command.cpp
  sensor_command.cpp scenes_command.cpp rgbd_command.cpp tracks_command.cpp
  scene_track_command.cpp)
target_link_libraries(orthonet-eval PRIVATE
  orthonet_evaluation orthonet_daemon_agent orthonet_core orthonet_warnings
  nlohmann_json::nlohmann_json opencv_imgcodecs opencv_imgproc)
install(TARGETS orthonet-eval RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)
