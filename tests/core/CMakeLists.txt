# core's tests, grouped as core/src is. Tests of core's own headers (normals, float16) see its
# private include path.
# They keep -O1, not the other tests' -O0: they compile core's inline headers (normals, distance
# kernels) and reference searches of their own, and under valgrind the suite took 171 s at -O0
# against 86 s at -O1 (docs/results/build.md).
if(CMAKE_BUILD_TYPE STREQUAL "RelWithDebInfo" OR CMAKE_BUILD_TYPE STREQUAL "Release")
  add_compile_options(-O1)
endif()
add_executable(orthonet_core_tests
  status_test.cpp
  options_validate_test.cpp
  geometry/object_cleanup_test.cpp
  geometry/pcd_decoder_test.cpp
  geometry/point_normals_test.cpp
  geometry/reference_frame_test.cpp
  geometry/stored_frames_test.cpp
  geometry/validation_test.cpp
  sensors/depth_image_test.cpp
  sensors/point_cloud2_test.cpp
  scenes/box_association_test.cpp
  scenes/scene_segmentation_test.cpp
  encoders/batching_encoder_test.cpp
  encoders/cnn_encoder_test.cpp
  encoders/colour_cue_test.cpp
  encoders/good_golden_test.cpp
  encoders/good_invariance_test.cpp
  encoders/projection_test.cpp
  encoders/view_renderer_test.cpp
  images/png_test.cpp
  memory/cluster_index_test.cpp
  memory/descriptor_matrix_test.cpp
  memory/distance_test.cpp
  memory/instance_memory_test.cpp
  memory/open_set_test.cpp
  memory/track_fusion_test.cpp
  memory/vote_rule_test.cpp)
target_include_directories(orthonet_core_tests PRIVATE ${PROJECT_SOURCE_DIR}/core/src)
target_link_libraries(orthonet_core_tests PRIVATE
  orthonet_core orthonet_test_support orthonet_warnings GTest::gtest_main GTest::gmock)
orthonet_gtest_suites(orthonet_core_tests LABELS unit)

# The trained classifier links libtorch: its own executable, so that the core tests above stay
# free of it (and the valgrind and TSan lists can choose).
add_executable(orthonet_classifier_tests classifier/descriptor_classifier_test.cpp)
target_link_libraries(orthonet_classifier_tests PRIVATE
  orthonet_classifier orthonet_warnings GTest::gtest_main)
orthonet_gtest_suites(orthonet_classifier_tests LABELS unit)

# Without the libtorch modules (the optional package not installed): their own processes, since a
# module is looked for once per process: each test case in a process of its own.
add_executable(orthonet_missing_module_tests classifier/missing_module_test.cpp
                                             encoders/missing_torch_engine_test.cpp)
target_link_libraries(orthonet_missing_module_tests PRIVATE
  orthonet_classifier orthonet_test_support orthonet_warnings GTest::gtest_main GTest::gmock)
orthonet_gtest_suites(orthonet_missing_module_tests EACH_CASE LABELS unit)
