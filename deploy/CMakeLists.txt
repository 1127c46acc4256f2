# What a robot PC gets: the model in the build tree, install rules for the service's files, and
# the Debian packages (cpack -G DEB in build/: orthonet_<version>_amd64.deb and orthonet-dev).

# --- The CNN's model, copied from ../shared/models (never committed) -------------------------
# The tests' $ORTHONET_SHARED_DIR, when set at configure time, moves the model's source with them.
if(DEFINED ENV{ORTHONET_SHARED_DIR})
  set(_model_source_default "$ENV{ORTHONET_SHARED_DIR}/models")
else()
  set(_model_source_default "${ORTHONET_SHARED_DIR_DEFAULT}/models")
endif()
set(ORTHONET_MODEL_SOURCE "${_model_source_default}" CACHE PATH
    "Folder holding mobilenetv2-12-int8-dequant-f32.onnx and its README.md")
set(_model_file mobilenetv2-12-int8-dequant-f32.onnx)
# build/share/orthonet/models: where build/server/orthonetd looks (share/orthonet/models beside
# its folder, as /usr/bin/orthonetd finds /usr/share/orthonet/models).
set(_model_build_dir ${PROJECT_BINARY_DIR}/share/orthonet/models)
set(_apache /usr/share/common-licenses/Apache-2.0)
if(EXISTS ${ORTHONET_MODEL_SOURCE}/${_model_file})
  set(_model_copies)
  foreach(_f ${_model_file} README.md)
    add_custom_command(OUTPUT ${_model_build_dir}/${_f}
      COMMAND ${CMAKE_COMMAND} -E copy ${ORTHONET_MODEL_SOURCE}/${_f} ${_model_build_dir}/${_f}
      DEPENDS ${ORTHONET_MODEL_SOURCE}/${_f} VERBATIM)
    list(APPEND _model_copies ${_model_build_dir}/${_f})
  endforeach()
  # The model is Apache-2.0 (its README); Debian ships the licence text with base-files.
  if(EXISTS ${_apache})
    add_custom_command(OUTPUT ${_model_build_dir}/LICENSE
      COMMAND ${CMAKE_COMMAND} -E copy ${_apache} ${_model_build_dir}/LICENSE
      DEPENDS ${_apache} VERBATIM)
    list(APPEND _model_copies ${_model_build_dir}/LICENSE)
  endif()
  add_custom_target(orthonet_model ALL DEPENDS ${_model_copies})
  add_dependencies(orthonetd orthonet_model)
  install(FILES ${_model_build_dir}/${_model_file} ${_model_build_dir}/README.md
          DESTINATION ${CMAKE_INSTALL_DATADIR}/orthonet/models COMPONENT runtime)
else()
  message(WARNING "no ${_model_file} in ${ORTHONET_MODEL_SOURCE} (ORTHONET_MODEL_SOURCE): the "
                  "build has no model, orthonetd needs cnn_model or encoder = good, and the "
                  "package cannot be made")
  # A package whose config runs the CNN must hold the model: cpack stops here instead.
  install(CODE "message(FATAL_ERROR \"no ${_model_file} in ${ORTHONET_MODEL_SOURCE}: set \"
                        \"ORTHONET_MODEL_SOURCE to the folder that holds it\")"
          COMPONENT runtime)
endif()

# --- Service files ----------------------------------------------------------------------------
# Absolute on purpose: a Debian 12 service unit lives in /lib/systemd/system, its config in /etc.
set(ORTHONET_SYSTEMD_UNIT_DIR /lib/systemd/system CACHE PATH "Where the systemd unit is installed")
set(ORTHONET_CONFIG_DIR /etc/orthonet CACHE PATH "Where orthonetd.conf is installed")
# The unit's ExecStart names the installed binary: /usr/bin/orthonetd in the package (the
# repository's unit), <prefix>/bin/orthonetd for another prefix, fixed at install time.
install(CODE "
  file(READ \"${CMAKE_CURRENT_SOURCE_DIR}/orthonetd.service\" _unit)
  string(REPLACE \"/usr/bin/orthonetd\" \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}/orthonetd\" _unit \"\${_unit}\")
  string(REPLACE \"/etc/orthonet/\" \"${ORTHONET_CONFIG_DIR}/\" _unit \"\${_unit}\")
  file(WRITE \"${PROJECT_BINARY_DIR}/deploy/orthonetd.service.installed\" \"\${_unit}\")"
  COMPONENT runtime)
install(FILES ${PROJECT_BINARY_DIR}/deploy/orthonetd.service.installed
        DESTINATION ${ORTHONET_SYSTEMD_UNIT_DIR} RENAME orthonetd.service COMPONENT runtime)
install(FILES orthonetd.conf DESTINATION ${ORTHONET_CONFIG_DIR} COMPONENT runtime)
# The teaching console's unit, installed disabled (postinst enables nothing), its binary path
# fixed as orthonetd's.
if(TARGET orthonet-console)
  install(CODE "
    file(READ \"${CMAKE_CURRENT_SOURCE_DIR}/orthonet-console.service\" _unit)
    string(REPLACE \"/usr/bin/orthonet-console\" \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}/orthonet-console\" _unit \"\${_unit}\")
    file(WRITE \"${PROJECT_BINARY_DIR}/deploy/orthonet-console.service.installed\" \"\${_unit}\")"
    COMPONENT runtime)
  install(FILES ${PROJECT_BINARY_DIR}/deploy/orthonet-console.service.installed
          DESTINATION ${ORTHONET_SYSTEMD_UNIT_DIR} RENAME orthonet-console.service COMPONENT runtime)
endif()

# --- Manual pages, from each program's --help (Debian package help2man) -----------------------
find_program(ORTHONET_HELP2MAN help2man)
set(_man ${PROJECT_BINARY_DIR}/deploy/man)
set(_pages)
if(ORTHONET_HELP2MAN)
  set(_programs orthonetd orthonet orthonet-eval)
  if(TARGET orthonet-console)
    list(APPEND _programs orthonet-console)
  endif()
  foreach(_prog ${_programs})
    if(_prog STREQUAL "orthonetd")
      set(_name "OrthographicNet object category learning and recognition daemon (gRPC)")
    elseif(_prog STREQUAL "orthonet")
      set(_name "command-line client of the orthonetd recognition daemon")
    elseif(_prog STREQUAL "orthonet-console")
      set(_name "teaching console: a web page that shows and teaches orthonetd's memory")
    else()
      set(_name "evaluate object descriptors and open-ended learning on a labelled dataset")
    endif()
    add_custom_command(OUTPUT ${_man}/${_prog}.1.gz
      COMMAND ${CMAKE_COMMAND} -E make_directory ${_man}
      COMMAND ${ORTHONET_HELP2MAN} --no-info --no-discard-stderr --section=1
        --version-string=${PROJECT_VERSION} --name=${_name} --output=${_man}/${_prog}.1
        $<TARGET_FILE:${_prog}>
      COMMAND gzip -9nf ${_man}/${_prog}.1
      DEPENDS ${_prog} VERBATIM)
    list(APPEND _pages ${_man}/${_prog}.1.gz)
  endforeach()
  install(FILES ${_pages} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1 COMPONENT runtime)
else()
  message(WARNING "help2man not found: no manual pages (the package has none)")
endif()

# --- Debian packages --------------------------------------------------------------------------
set(ORTHONET_PACKAGE_MAINTAINER "orthonet developers <orthonet@example.org>" CACHE STRING
    "Maintainer of the Debian packages (control file and changelog)")
# Debian wants a compressed changelog and a copyright file in each package's doc folder.
set(_doc ${PROJECT_BINARY_DIR}/deploy/doc)
configure_file(debian/changelog.in ${_doc}/changelog @ONLY)
add_custom_command(OUTPUT ${_doc}/changelog.gz
  COMMAND gzip -9nc ${_doc}/changelog > ${_doc}/changelog.gz
  DEPENDS ${_doc}/changelog VERBATIM)
add_custom_target(orthonet_package_docs ALL DEPENDS ${_doc}/changelog.gz ${_pages})
foreach(_pkg orthonet orthonet-dev orthonet-classifier)
  if(_pkg STREQUAL "orthonet")
    set(_component runtime)
  elseif(_pkg STREQUAL "orthonet-dev")
    set(_component dev)
  else()
    set(_component classifier)
  endif()
  install(FILES debian/copyright ${_doc}/changelog.gz
          DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/${_pkg} COMPONENT ${_component})
endforeach()

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME orthonet)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "${ORTHONET_PACKAGE_MAINTAINER}")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL runtime dev classifier)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_GENERATE_SHLIBS ON)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_NAME orthonet)
# python3 for the client module in dist-packages; its gRPC modules are recommended only (the
# daemon and the CLI do not need them).
set(CPACK_DEBIAN_RUNTIME_PACKAGE_DEPENDS "python3")
set(CPACK_DEBIAN_RUNTIME_PACKAGE_RECOMMENDS "python3-grpcio, python3-protobuf")
# The trained classifier head (TrainClassifier) needs libtorch: its module is a package of its
# own, so that a robot that does not train one does not install libtorch (200 MB).
set(CPACK_DEBIAN_RUNTIME_PACKAGE_SUGGESTS "orthonet-classifier")
set(CPACK_DEBIAN_RUNTIME_PACKAGE_CONTROL_EXTRA
    ${CMAKE_CURRENT_SOURCE_DIR}/debian/conffiles ${CMAKE_CURRENT_SOURCE_DIR}/debian/postinst
    ${CMAKE_CURRENT_SOURCE_DIR}/debian/prerm ${CMAKE_CURRENT_SOURCE_DIR}/debian/postrm)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_CONTROL_STRICT_PERMISSION ON)
# The first line is the synopsis; CPack indents the rest and turns empty lines into " .".
set(CPACK_COMPONENT_RUNTIME_DESCRIPTION
    "3D object category learning and recognition daemon (OrthographicNet)
orthonetd learns object categories from a few point clouds taught on site and
recognizes them, without retraining and without forgetting (OrthographicNet:
orthographic projections of the object in its own frame, an ImageNet
MobileNet-v2 per view, instance-based learning). Robots and tools talk to it
over gRPC; the learned memory lives in SQLite under /var/lib/orthonet.

This package has the daemon with its systemd unit and configuration, the
orthonet command-line client, orthonet-eval, the Python client, the
MobileNet-v2 model and orthonet-console, a teaching page for a browser
(its systemd unit installed disabled).")
set(CPACK_DEBIAN_DEV_PACKAGE_NAME orthonet-dev)
set(CPACK_DEBIAN_DEV_PACKAGE_SECTION libdevel)
set(CPACK_DEBIAN_DEV_PACKAGE_DEPENDS "libgrpc++-dev, libprotobuf-dev, protobuf-compiler-grpc")
# orthonet/client/pcl_cloud.h (header-only, for robots that hold PCL clouds) includes PCL.
set(CPACK_DEBIAN_DEV_PACKAGE_SUGGESTS "libpcl-dev")
set(CPACK_COMPONENT_DEV_DESCRIPTION
    "C++ client library of the orthonet recognition daemon
The static orthonet::client library and its headers (one method per RPC of
orthonet.v1.Recognizer, each with a deadline), with the generated API and a
CMake package: find_package(orthonet CONFIG) and link orthonet::client.")
set(CPACK_DEBIAN_CLASSIFIER_PACKAGE_NAME orthonet-classifier)
set(CPACK_DEBIAN_CLASSIFIER_PACKAGE_SECTION science)
set(CPACK_DEBIAN_CLASSIFIER_PACKAGE_DEPENDS "orthonet (= ${PROJECT_VERSION})")
# OpenBLAS trains about five times faster than the reference BLAS libtorch falls back to.
set(CPACK_DEBIAN_CLASSIFIER_PACKAGE_RECOMMENDS "libopenblas0-pthread")
set(CPACK_COMPONENT_CLASSIFIER_DESCRIPTION
    "libtorch modules for the orthonet recognition daemon
The libtorch modules that orthonetd loads: its faster CNN engine (cnn_engine
auto or torch; the same descriptors as OpenCV DNN's), and the one that trains
and runs the paper's classifier over its learned memory (TrainClassifier;
docs/api.md). Without this package the daemon runs its CNN on OpenCV DNN and
recognizes by its memory alone.")
include(CPack)
