# orthonet_core: the OrthographicNet method. Knows nothing of gRPC, SQLite or logging.
# include/orthonet/core/ is the interface its users read; src/ is grouped by topic, and the
# headers there (point_normals.h, distance_kernels.h, half_float.h, run_on_threads.h) are core's
# own: PRIVATE, like OpenCV DNN (behind CnnEncoder's pimpl) and PCL.
add_library(orthonet_core
  src/file_bytes.cpp
  src/status.cpp
  # geometry: the cloud, its validation and cleanup, its frame, the prepared object, the stored
  # frames, the points a camera sees
  src/geometry/cleanup_keys.cpp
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
  src/encoders/colour_cue_encoder.cpp
  src/encoders/colour_histogram.cpp
  src/encoders/colour_view.cpp
  src/encoders/convolution_chain.cpp
  src/encoders/encoder.cpp
  src/encoders/encoder_keys.cpp
  src/encoders/encoder_factory.cpp
  src/encoders/good_descriptor.cpp
  src/encoders/pooling.cpp
  src/encoders/projection.cpp
  src/encoders/torch_cnn_module.cpp
  src/encoders/vfh_encoder.cpp
  src/encoders/view_renderer.cpp
  # sensors: depth images and ROS PointCloud2 layouts, back-projected and decoded
  src/sensors/depth_image.cpp
  src/sensors/point_cloud2.cpp
  # scenes: the objects on a table, cut out of a whole frame, and followed from frame to frame
  src/scenes/box_association.cpp
  src/scenes/cluster_repair.cpp
  src/scenes/scene_keys.cpp
  src/scenes/scene_segmentation.cpp
  # images: PNG files of 8-bit images
  src/images/png.cpp
  # memory: distances and their kernels, the descriptor matrix, the cluster index, the instance
  # memory, the vote rule, category labels, a track's fusion and key views
  src/memory/category_label.cpp
  src/memory/cluster_index.cpp
  src/memory/descriptor_matrix.cpp
  src/memory/distance.cpp
  src/memory/distance_kernels.cpp
  src/memory/instance_memory.cpp
  src/memory/key_views.cpp
  src/memory/open_set.cpp
  src/memory/open_set_keys.cpp
  src/memory/track_fusion.cpp
  src/memory/vote_rule.cpp
  # modules: finding and opening the libtorch modules (the CNN engine's and the classifier's)
  src/modules/module_loader.cpp)
target_include_directories(orthonet_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                         PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(orthonet_core
  PUBLIC Eigen3::Eigen opencv_core
  PRIVATE orthonet_warnings opencv_dnn opencv_imgproc opencv_rgbd OpenSSL::Crypto PNG::PNG
          ${PCL_LIBRARIES} ${CMAKE_DL_LIBS})
# dlib's assignment (header only, Debian libdlib-dev) matches a frame's objects to those followed.
find_path(DLIB_INCLUDE_DIR dlib/optimization/max_cost_assignment.h REQUIRED)
target_include_directories(orthonet_core SYSTEM PRIVATE ${DLIB_INCLUDE_DIR})
# PCL is an implementation detail of the PCD reader and the normals: its headers stay private.
target_include_directories(orthonet_core SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(orthonet_core PRIVATE ${PCL_DEFINITIONS})
# Every Recognize's cleanup compiles PCL's search and filter templates here (PCL_NO_PRECOMPILE)
# instead of calling Debian's PCL libraries, whose FLANN enters an OpenMP region for every single
# neighbour query: a ModelNet10 chair's cleanup takes 1.4 ms instead of 2.5, with bit-identical
# output (docs/results/speed.md). The scene segmentation gains 8% that way for 87 s more
# compiling, so it stays on the libraries. PCL's MLS template then trips GCC's
# maybe-uninitialized (clang has no such warning), which is PCL's to fix, not ours.
set_source_files_properties(src/geometry/object_cleanup.cpp PROPERTIES
  COMPILE_DEFINITIONS PCL_NO_PRECOMPILE
  COMPILE_OPTIONS $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
set_target_properties(orthonet_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

# A libtorch module, two levels below LIBDIR (a private module, not a library for ldconfig), in
# the orthonet-classifier package (deploy/CMakeLists.txt): libtorch only comes with it. `loader`,
# the one file that finds it, is told where it is built and installed (MACRO_BUILD and
# MACRO_RELATIVE) on that file alone: the build tree's path differs between clones, and a
# definition on a target would miss the compiler cache for every file of it.
function(orthonet_torch_module target source loader macro)
  add_library(${target} MODULE ${source})
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include
                                               ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(${target} PRIVATE orthonet_warnings torch)
  set_target_properties(${target} PROPERTIES CXX_VISIBILITY_PRESET hidden)
  install(TARGETS ${target}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/orthonet/modules COMPONENT classifier)
  set_source_files_properties(${loader} PROPERTIES COMPILE_DEFINITIONS
    "${macro}_BUILD=\"$<TARGET_FILE:${target}>\";${macro}_RELATIVE=\"${CMAKE_INSTALL_LIBDIR}/orthonet/modules/$<TARGET_FILE_NAME:${target}>\"")
endfunction()

# The trained classifier over descriptors (paper V-B): a front end in orthonet_classifier, and
# its libtorch backend in a module that the front end loads on first use, so that libtorch (1 s
# and 60 MB of private memory to load, docs/results/trained_classifier.md) costs nothing to a
# process that never trains or loads a classifier. The CNN's libtorch engine (cnn_engine,
# encoders/torch_cnn_backend.h) is a module for the same reason, loaded only by an encoder that
# asks for it. None of them is part of the fuzz tree.
if(NOT ORTHONET_FUZZ)
  orthonet_torch_module(orthonet_torch_classifier src/classifier/torch_classifier.cpp
                        src/classifier/classifier_module.cpp ORTHONET_CLASSIFIER_MODULE)
  orthonet_torch_module(orthonet_torch_cnn src/encoders/torch_cnn.cpp
                        src/encoders/torch_cnn_module.cpp ORTHONET_TORCH_CNN_MODULE)
  add_dependencies(orthonet_core orthonet_torch_cnn)

  add_library(orthonet_classifier src/classifier/descriptor_classifier.cpp
                                  src/classifier/classifier_module.cpp)
  target_link_libraries(orthonet_classifier PUBLIC orthonet_core PRIVATE orthonet_warnings)
  target_include_directories(orthonet_classifier PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  add_dependencies(orthonet_classifier orthonet_torch_classifier)
  set_target_properties(orthonet_classifier PROPERTIES POSITION_INDEPENDENT_CODE ON)
endif()
