add_test(NAME systemd_unit_verify
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_unit.sh $<TARGET_FILE:orthonetd>
    ${PROJECT_SOURCE_DIR}/deploy/orthonetd.service)
set_tests_properties(systemd_unit_verify PROPERTIES SKIP_RETURN_CODE 77 LABELS deploy)

# The shipped config file parses and every key in it is known to this orthonetd.
add_test(NAME default_config_parses
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/../integration/with_daemon.sh $<TARGET_FILE:orthonetd>
    --config ${PROJECT_SOURCE_DIR}/deploy/orthonetd.conf -- $<TARGET_FILE:orthonet> --target @TARGET@ info)
set_tests_properties(default_config_parses PROPERTIES LABELS deploy)
