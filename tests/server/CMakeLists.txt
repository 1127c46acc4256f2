# The daemon's configuration parser, shutdown gate and health service, tested on their own
# (server/ has no library: compile them in).
add_executable(orthonet_server_tests config_test.cpp request_gate_test.cpp health_service_test.cpp
  model_locator_test.cpp ${PROJECT_SOURCE_DIR}/server/model_locator.cpp
  ${PROJECT_SOURCE_DIR}/server/config.cpp ${PROJECT_SOURCE_DIR}/server/request_gate.cpp
  ${PROJECT_SOURCE_DIR}/server/health_service.cpp)
target_include_directories(orthonet_server_tests PRIVATE ${PROJECT_SOURCE_DIR}/server)
target_link_libraries(orthonet_server_tests PRIVATE orthonet_core orthonet_proto orthonet_warnings GTest::gtest_main GTest::gmock Threads::Threads)
gtest_discover_tests(orthonet_server_tests DISCOVERY_TIMEOUT 60)
