find_package(nlohmann_json 3 REQUIRED)

# Dataset manifests (shared format) and the offline protocol, used by orthonet-eval and the
# accuracy tests.
add_library(orthonet_evaluation manifest.cpp offline_evaluation.cpp)
target_include_directories(orthonet_evaluation PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(orthonet_evaluation PUBLIC orthonet_core PRIVATE orthonet_warnings Threads::Threads)

add_executable(orthonet-eval main.cpp)
target_link_libraries(orthonet-eval PRIVATE
  orthonet_evaluation orthonet_core orthonet_warnings nlohmann_json::nlohmann_json opencv_imgcodecs)
