# libFuzzer targets on the paths that take bytes from the network (configure with
# -DORTHONET_FUZZ=ON and clang; tests/fuzz/run.sh builds and runs them).
foreach(target pcd_fuzzer cloud_fuzzer)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE orthonet_core orthonet_warnings)
  # cloud_fuzzer drives core's own normals (core/src/geometry/point_normals.h).
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/core/src)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
