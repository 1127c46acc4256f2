# orthonet_server: the daemon's parts (config, the RPC service and its pipeline, recognition,
# the learned memory and its classifier head, health, housekeeping, systemd notifications);
# wires core, storage and the generated gRPC service. orthonetd is its main(); the server tests link the library.
find_package(nlohmann_json 3 REQUIRED)
add_library(orthonet_server
  access_control.cpp
  classifier_head.cpp
  classifier_mode.cpp
  config.cpp
  health_service.cpp
  housekeeping.cpp
  learned_memory.cpp
  model_locator.cpp
  proto_convert.cpp
  recent_views.cpp
  recognition.cpp
  recognizer_service.cpp
  request_gate.cpp
  rpc_log.cpp
  rpc_stats.cpp
  systemd_notify.cpp)
target_include_directories(orthonet_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# sd_notify for Type=notify and the watchdog (Debian libsystemd-dev).
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBSYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
target_compile_definitions(orthonet_server PUBLIC ORTHONET_VERSION="${PROJECT_VERSION}")
target_link_libraries(orthonet_server
  PUBLIC orthonet_core orthonet_classifier orthonet_storage orthonet_proto gRPC::grpc++
         spdlog::spdlog Threads::Threads
  PRIVATE orthonet_warnings PkgConfig::LIBSYSTEMD nlohmann_json::nlohmann_json)

add_executable(orthonetd main.cpp)
target_link_libraries(orthonetd PRIVATE orthonet_server orthonet_warnings gRPC::grpc++_reflection)
install(TARGETS orthonetd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)
