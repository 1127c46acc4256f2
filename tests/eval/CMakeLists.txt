add_executable(orthonet_eval_tests open_ended_protocol_test.cpp thin_cloud_test.cpp
  scene_segmentation_accuracy_test.cpp classifier_evaluation_test.cpp)
target_link_libraries(orthonet_eval_tests PRIVATE
  orthonet_evaluation orthonet_test_support orthonet_warnings GTest::gtest_main)
orthonet_gtest_suites(orthonet_eval_tests LABELS unit eval TIMEOUT 60)
# orthonetd and orthonet-eval name the settings they share alike (one key table behind both).
add_test(NAME settings_flags_match_daemon_keys
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/settings_flags_test.sh $<TARGET_FILE:orthonetd>
    $<TARGET_FILE:orthonet-eval>)
set_tests_properties(settings_flags_match_daemon_keys PROPERTIES LABELS "unit;eval" TIMEOUT 60)
# orthonet-eval rgbd through a scratch orthonetd on wrgbd_dev's real colour + depth crops.
add_test(NAME eval_rgbd_through_daemon
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/rgbd_through_daemon_test.sh ${PROJECT_BINARY_DIR})
set_tests_properties(eval_rgbd_through_daemon PROPERTIES LABELS "integration;eval" TIMEOUT 300)
