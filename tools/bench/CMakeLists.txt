find_package(benchmark REQUIRED)
add_executable(orthonet_stage_benchmark stage_benchmark.cpp)
target_link_libraries(orthonet_stage_benchmark PRIVATE orthonet_core orthonet_warnings benchmark::benchmark)
target_compile_definitions(orthonet_stage_benchmark PRIVATE ORTHONET_SHARED_DIR="${ORTHONET_SHARED_DIR_DEFAULT}")

# Load generator over gRPC, with the in-process CNN reference.
add_executable(orthonet-bench load_generator.cpp)
target_link_libraries(orthonet-bench PRIVATE
  orthonet_client orthonet_evaluation orthonet_core orthonet_warnings Threads::Threads)

# Durable commit and start-up load of 100k views (SQLite + RAM index).
add_executable(orthonet_storage_benchmark storage_benchmark.cpp)
target_link_libraries(orthonet_storage_benchmark PRIVATE
  orthonet_storage orthonet_core orthonet_warnings benchmark::benchmark)

# Approximate search (HNSW from Debian's libhnswlib-dev, header only) against the exact scan.
find_path(HNSWLIB_INCLUDE_DIR hnswlib/hnswlib.h)
if(HNSWLIB_INCLUDE_DIR)
  add_executable(orthonet_index_benchmark index_benchmark.cpp)
  target_include_directories(orthonet_index_benchmark SYSTEM PRIVATE ${HNSWLIB_INCLUDE_DIR})
  target_link_libraries(orthonet_index_benchmark PRIVATE
    orthonet_evaluation orthonet_core orthonet_warnings Threads::Threads)
else()
  message(STATUS "hnswlib not found (apt-get install libhnswlib-dev): no orthonet_index_benchmark")
endif()

# A fleet of daemons on one memory: replication lag and teach throughput (docs/results/fleet.md).
add_executable(orthonet-fleet-bench fleet_bench.cpp)
target_link_libraries(orthonet-fleet-bench PRIVATE
  orthonet_client orthonet_evaluation orthonet_warnings Threads::Threads)

# The daemon's CNN engines side by side: OpenCV DNN against libtorch float32 and bfloat16, each
# with its ModelNet10 accuracy (issue 44; docs/results/speed.md).
add_executable(orthonet-cnn-engines cnn_engines.cpp)
target_link_libraries(orthonet-cnn-engines PRIVATE
  orthonet_evaluation orthonet_core orthonet_warnings ${OpenCV_LIBS})
