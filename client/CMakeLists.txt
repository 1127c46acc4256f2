# orthonet_client: the C++ client library (depends only on the generated API) and the CLI.
add_library(orthonet_client src/client.cpp)
target_include_directories(orthonet_client PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(orthonet_client PUBLIC orthonet_proto gRPC::grpc++ PRIVATE orthonet_warnings)

add_executable(orthonet cli/main.cpp)
target_link_libraries(orthonet PRIVATE orthonet_client orthonet_warnings)
