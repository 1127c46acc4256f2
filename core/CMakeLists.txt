# orthonet_core: the OrthographicNet method. Knows nothing of gRPC, SQLite or logging.
# include/orthonet/core/ is the interface its users read; src/ is grouped by topic, and the
# headers there (point_normals.h, distance_kernels.h, half_float.h, run_on_threads.h) are core's
# own: PRIVATE, like OpenCV DNN (behind CnnEncoder's pimpl) and PCL.
add_library(orthonet_core
  src/status.cpp
  # geometry: the cloud, its validation and cleanup, its frame, the prepared object, the stored
  # frames, the points a camera sees
  src/geometry/cloud.cpp
  src/geometry/object_cleanup.cpp
  src/geometry/pcd_decoder.cpp
  src/geometry/point_normals.cpp
  src/geometry/prepared_object.cpp
  src/geometry/reference_frame.cpp
  src/geometry/stored_frames.cpp
  src/geometry/validation.cpp
  src/geometry/visible_points.cpp
  # encoders: the interface, the factory, the batching queue, GOOD, VFH and the CNN with its
  # projections, renderer and pooling
  src/encoders/batching_encoder.cpp
  src/encoders/cnn_encoder.cpp
  src/encoders/encoder.cpp
  src/encoders/encoder_factory.cpp
  src/encoders/good_descriptor.cpp
  src/encoders/pooling.cpp
  src/encoders/projection.cpp
  src/encoders/vfh_encoder.cpp
  src/encoders/view_renderer.cpp
  # sensors: depth images and ROS PointCloud2 layouts, back-projected and decoded
  src/sensors/depth_image.cpp
  src/sensors/point_cloud2.cpp
  # scenes: the objects on a table, cut out of a whole frame
  src/scenes/scene_segmentation.cpp
  # memory: distances and their kernels, the descriptor matrix, the cluster index, the instance
  # memory, the vote rule, category labels
  src/memory/category_label.cpp
  src/memory/cluster_index.cpp
  src/memory/descriptor_matrix.cpp
  src/memory/distance.cpp
  src/memory/distance_kernels.cpp
  src/memory/instance_memory.cpp
  src/memory/open_set.cpp
  src/memory/vote_rule.cpp)
target_include_directories(orthonet_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                         PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(orthonet_core
  PUBLIC Eigen3::Eigen opencv_core
  PRIVATE orthonet_warnings opencv_dnn opencv_imgproc opencv_rgbd OpenSSL::Crypto ${PCL_LIBRARIES})
# PCL is an implementation detail of the PCD reader and the normals: its headers stay private.
target_include_directories(orthonet_core SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(orthonet_core PRIVATE ${PCL_DEFINITIONS})
set_target_properties(orthonet_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
