# The daemon's configuration parser and shutdown gate, tested on their own (server/ has no
# library: compile them in).
add_executable(orthonet_server_tests config_test.cpp request_gate_test.cpp
  ${PROJECT_SOURCE_DIR}/server/config.cpp ${PROJECT_SOURCE_DIR}/server/request_gate.cpp)
target_include_directories(orthonet_server_tests PRIVATE ${PROJECT_SOURCE_DIR}/server)
target_link_libraries(orthonet_server_tests PRIVATE orthonet_core orthonet_warnings GTest::gtest_main GTest::gmock Threads::Threads)
gtest_discover_tests(orthonet_server_tests DISCOVERY_TIMEOUT 60)
