# orthonetd: the daemon. Wires core, storage and the generated gRPC service.
add_executable(orthonetd
  main.cpp
  config.cpp
  model_locator.cpp
  learned_memory.cpp
  recent_views.cpp
  proto_convert.cpp
  recognizer_service.cpp
  rpc_log.cpp
  housekeeping.cpp
  access_control.cpp
  rpc_stats.cpp
  systemd_notify.cpp
  request_gate.cpp
  health_service.cpp)
# sd_notify for Type=notify and the watchdog (Debian libsystemd-dev).
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBSYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
target_compile_definitions(orthonetd PRIVATE ORTHONET_VERSION="${PROJECT_VERSION}")
target_link_libraries(orthonetd PRIVATE
  orthonet_warnings orthonet_core orthonet_storage orthonet_proto
  gRPC::grpc++ gRPC::grpc++_reflection spdlog::spdlog Threads::Threads PkgConfig::LIBSYSTEMD)
install(TARGETS orthonetd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)
