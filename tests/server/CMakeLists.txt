# The daemon's parts in process, through the orthonet_server library: the configuration parser,
# the model locator, the shutdown gate, the health service, the RPC guard, RecognitionPipeline
# (teach, correct, recognize, retries) and Operations (reads, backup, re-encode, copy) with a real
# encoder and real SQLite memories; LearnedMemory following another writer through the change log.
add_executable(orthonet_server_tests config_test.cpp request_gate_test.cpp health_service_test.cpp
  model_locator_test.cpp recognition_pipeline_test.cpp learned_memory_test.cpp rpc_guard_test.cpp
  operations_test.cpp track_store_test.cpp track_pipeline_test.cpp
  scene_streams_test.cpp stream_frames_test.cpp)
target_link_libraries(orthonet_server_tests PRIVATE
  orthonet_server orthonet_test_support orthonet_warnings SQLite::SQLite3 GTest::gtest_main
  GTest::gmock)
orthonet_gtest_suites(orthonet_server_tests LABELS unit)
