add_executable(orthonet_core_tests
  good_golden_test.cpp
  good_invariance_test.cpp
  reference_frame_test.cpp
  projection_test.cpp
  point_normals_test.cpp
  view_renderer_test.cpp
  distance_test.cpp
  validation_test.cpp
  instance_memory_test.cpp
  vote_rule_test.cpp
  descriptor_matrix_test.cpp
  cluster_index_test.cpp
  pcd_decoder_test.cpp
  cnn_encoder_test.cpp
  batching_encoder_test.cpp
  stored_frames_test.cpp)
target_link_libraries(orthonet_core_tests PRIVATE
  orthonet_core orthonet_test_support orthonet_warnings GTest::gtest_main GTest::gmock opencv_imgcodecs)
gtest_discover_tests(orthonet_core_tests DISCOVERY_TIMEOUT 60)
