# Generated C++ for the orthonet API plus the standard gRPC health service, so that server
# reflection can describe both (grpcurl describe grpc.health.v1.Health).
set(ORTHONET_HEALTH_PROTO_ROOT "/usr/share/grpc-proto"
    CACHE PATH "Directory holding grpc/health/v1/health.proto (Debian package grpc-proto)")

set(_gen_dir ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${_gen_dir})

# protoc with both import roots; outputs mirror the proto paths under gen/.
function(orthonet_generate root rel out_var)
  get_filename_component(_dir ${rel} DIRECTORY)
  get_filename_component(_name ${rel} NAME_WE)
  set(_base ${_gen_dir}/${_dir}/${_name})
  set(_outs ${_base}.pb.h ${_base}.pb.cc ${_base}.grpc.pb.h ${_base}.grpc.pb.cc)
  add_custom_command(
    OUTPUT ${_outs}
    COMMAND protobuf::protoc
      --proto_path=${CMAKE_CURRENT_SOURCE_DIR} --proto_path=${ORTHONET_HEALTH_PROTO_ROOT}
      --cpp_out=${_gen_dir} --grpc_out=${_gen_dir}
      --plugin=protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>
      ${root}/${rel}
    DEPENDS ${root}/${rel} protobuf::protoc gRPC::grpc_cpp_plugin
    COMMENT "protoc ${rel}"
    VERBATIM)
  set(${out_var} ${_outs} PARENT_SCOPE)
endfunction()

orthonet_generate(${CMAKE_CURRENT_SOURCE_DIR} orthonet/v1/orthonet.proto _api_srcs)
orthonet_generate(${ORTHONET_HEALTH_PROTO_ROOT} grpc/health/v1/health.proto _health_srcs)

add_library(orthonet_proto ${_api_srcs} ${_health_srcs})
target_include_directories(orthonet_proto SYSTEM PUBLIC $<BUILD_INTERFACE:${_gen_dir}>)
target_include_directories(orthonet_proto PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                                 $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
set_target_properties(orthonet_proto PROPERTIES EXPORT_NAME proto)
# orthonet-dev (client/CMakeLists.txt installs the library): the generated API headers and the
# .proto (not health.pb.h: grpc/ is gRPC's own include folder).
install(DIRECTORY ${_gen_dir}/orthonet DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT dev
        FILES_MATCHING PATTERN "*.pb.h")
install(DIRECTORY include/orthonet DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT dev)
install(FILES orthonet/v1/orthonet.proto DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/orthonet/v1
        COMPONENT dev)
target_link_libraries(orthonet_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
set_target_properties(orthonet_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)
