add_test(NAME systemd_unit_verify
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_unit.sh $<TARGET_FILE:orthonetd>
    ${PROJECT_SOURCE_DIR}/deploy/orthonetd.service)
set_tests_properties(systemd_unit_verify PROPERTIES SKIP_RETURN_CODE 77 LABELS deploy)
if(TARGET orthonet-console)
  add_test(NAME systemd_console_unit_verify
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_unit.sh $<TARGET_FILE:orthonet-console>
      ${PROJECT_SOURCE_DIR}/deploy/orthonet-console.service)
  set_tests_properties(systemd_console_unit_verify PROPERTIES SKIP_RETURN_CODE 77 LABELS deploy)
endif()

# The shipped config file parses and every key in it is known to this orthonetd.
add_test(NAME default_config_parses
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/../integration/with_daemon.sh $<TARGET_FILE:orthonetd>
    --config ${PROJECT_SOURCE_DIR}/deploy/orthonetd.conf -- $<TARGET_FILE:orthonet> --target @TARGET@ info)
set_tests_properties(default_config_parses PROPERTIES LABELS deploy)

# Where orthonetd finds its model (the build's copy, $ORTHONET_MODEL_DIR, none: exit 2 saying
# where it looked) and what --version says of it.
add_test(NAME model_lookup
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/model_lookup_test.sh $<TARGET_FILE:orthonetd>)
set_tests_properties(model_lookup PROPERTIES LABELS deploy)

# docs/configuration.md is the generated page of the configuration table, not a stale copy.
add_test(NAME configuration_docs_current
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/configuration_docs_test.sh $<TARGET_FILE:orthonetd>
    ${PROJECT_SOURCE_DIR}/docs/configuration.md)
set_tests_properties(configuration_docs_current PROPERTIES LABELS deploy)
