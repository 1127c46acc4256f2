# What a robot PC gets: the model in the build tree.

# --- The CNN's model, copied from ../shared/models (never committed) -------------------------
set(ORTHONET_MODEL_SOURCE "${ORTHONET_SHARED_DIR_DEFAULT}/models" CACHE PATH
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
else()
  message(WARNING "no ${_model_file} in ${ORTHONET_MODEL_SOURCE} (ORTHONET_MODEL_SOURCE): the "
                  "build has no model, orthonetd needs cnn_model or encoder = good")
endif()
