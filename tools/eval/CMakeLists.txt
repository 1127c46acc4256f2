find_package(nlohmann_json 3 REQUIRED)

# Dataset manifests (shared format), used by the evaluation tool and the tests.
add_library(orthonet_dataset manifest.cpp)
target_include_directories(orthonet_dataset PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(orthonet_dataset PUBLIC orthonet_core PRIVATE orthonet_warnings)

add_executable(orthonet-eval main.cpp offline_evaluation.cpp)
target_link_libraries(orthonet-eval PRIVATE
  orthonet_dataset orthonet_core orthonet_warnings nlohmann_json::nlohmann_json Threads::Threads)
