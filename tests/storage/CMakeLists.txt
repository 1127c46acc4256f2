add_executable(orthonet_storage_tests database_test.cpp)
target_link_libraries(orthonet_storage_tests PRIVATE
  orthonet_storage SQLite::SQLite3 orthonet_warnings GTest::gtest_main GTest::gmock)
gtest_discover_tests(orthonet_storage_tests DISCOVERY_TIMEOUT 60)
