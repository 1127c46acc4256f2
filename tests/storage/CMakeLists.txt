# The storage test suite against the MemoryStore interface (every backend), and the SQLite
# backend's own tests (they include its private header).
add_executable(orthonet_storage_tests memory_store_test.cpp sqlite_store_test.cpp)
target_include_directories(orthonet_storage_tests PRIVATE ${PROJECT_SOURCE_DIR}/storage/src)
target_link_libraries(orthonet_storage_tests PRIVATE
  orthonet_storage orthonet_test_support SQLite::SQLite3 orthonet_warnings GTest::gtest_main GTest::gmock)
orthonet_gtest_suites(orthonet_storage_tests LABELS unit)
