# The daemon's configuration parser, tested on its own (server/ has no library: compile it in).
add_executable(orthonet_server_tests config_test.cpp ${PROJECT_SOURCE_DIR}/server/config.cpp)
target_include_directories(orthonet_server_tests PRIVATE ${PROJECT_SOURCE_DIR}/server)
target_link_libraries(orthonet_server_tests PRIVATE orthonet_core orthonet_warnings GTest::gtest_main GTest::gmock)
gtest_discover_tests(orthonet_server_tests DISCOVERY_TIMEOUT 60)
