# orthonet_server: the daemon's parts in three rooms, each depending only on those below it:
#   rpc/     the orthonet.v1 service (handlers that translate and call the app, all proto
#            conversion, the RPC policy table, the guard, statistics, tokens, health, the
#            shutdown gate);
#   app/     what the daemon does on core and storage types (RecognitionPipeline, LearnedMemory
#            and its ClassifierHead, Operations: reads, backup, training, re-encode, copy);
#   daemon/  the process (main, configuration, signals, TLS, systemd, housekeeping).
# orthonetd is daemon/main.cpp; the server tests link the library.
find_package(nlohmann_json 3 REQUIRED)
add_library(orthonet_server
  app/classifier_head.cpp
  app/classifier_mode.cpp
  app/learned_memory.cpp
  app/log.cpp
  app/operations.cpp
  app/recent_views.cpp
  app/recognition_pipeline.cpp
  app/scene_streams.cpp
  app/stored_view_cloud.cpp
  app/track_store.cpp
  rpc/access_control.cpp
  rpc/health_service.cpp
  rpc/operator_replies.cpp
  rpc/proto_convert.cpp
  rpc/recognizer_service.cpp
  rpc/request_gate.cpp
  rpc/rpc_stats.cpp
  rpc/stream_frames.cpp
  daemon/config.cpp
  daemon/config_table.cpp
  daemon/housekeeping.cpp
  daemon/model_locator.cpp
  daemon/signals.cpp
  daemon/systemd_notify.cpp
  daemon/tls_credentials.cpp)
target_include_directories(orthonet_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# sd_notify for Type=notify and the watchdog (Debian libsystemd-dev).
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBSYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
target_compile_definitions(orthonet_server PUBLIC ORTHONET_VERSION="${PROJECT_VERSION}")
target_link_libraries(orthonet_server
  PUBLIC orthonet_core orthonet_classifier orthonet_storage orthonet_proto gRPC::grpc++
         spdlog::spdlog Threads::Threads
  PRIVATE orthonet_warnings PkgConfig::LIBSYSTEMD nlohmann_json::nlohmann_json)

add_executable(orthonetd daemon/main.cpp)
target_link_libraries(orthonetd PRIVATE orthonet_server orthonet_warnings gRPC::grpc++_reflection)
install(TARGETS orthonetd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)
