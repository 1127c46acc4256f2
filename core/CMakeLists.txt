# orthonet_core: the OrthographicNet method. Knows nothing of gRPC, SQLite or logging.
add_library(orthonet_core
  src/status.cpp
  src/cloud.cpp
  src/validation.cpp
  src/reference_frame.cpp
  src/projection.cpp
  src/point_normals.cpp
  src/prepared_object.cpp
  src/stored_frames.cpp
  src/encoder.cpp
  src/batching_encoder.cpp
  src/good_descriptor.cpp
  src/distance.cpp
  src/distance_kernels.cpp
  src/descriptor_matrix.cpp
  src/cluster_index.cpp
  src/instance_memory.cpp
  src/pcd_decoder.cpp
  src/category_label.cpp
  src/encoder_factory.cpp
  src/view_renderer.cpp
  src/pooling.cpp
  src/vote_rule.cpp
  src/cnn_encoder.cpp
  src/vfh_encoder.cpp)
target_include_directories(orthonet_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(orthonet_core
  PUBLIC Eigen3::Eigen opencv_core opencv_dnn
  PRIVATE orthonet_warnings opencv_imgproc OpenSSL::Crypto ${PCL_LIBRARIES})
# PCL is an implementation detail of the PCD reader: its headers stay private.
target_include_directories(orthonet_core SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(orthonet_core PRIVATE ${PCL_DEFINITIONS})
set_target_properties(orthonet_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
