# The client's shipped headers, compiled and run as a robot's code would use them: pcl_cloud.h
# (header-only, for robots that hold PCL clouds).
add_executable(orthonet_client_tests pcl_cloud_test.cpp)
target_link_libraries(orthonet_client_tests PRIVATE orthonet_client orthonet_warnings
  ${PCL_LIBRARIES} GTest::gtest_main)
target_include_directories(orthonet_client_tests SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(orthonet_client_tests PRIVATE ${PCL_DEFINITIONS})
orthonet_gtest_suites(orthonet_client_tests LABELS unit)
