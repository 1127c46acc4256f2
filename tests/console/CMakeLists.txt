# The teaching console in a real browser: Debian's headless Chromium through chromedriver and
# Selenium (python3-selenium), against a real orthonetd on the default CNN with a tokens file.
find_program(ORTHONET_CHROMIUM chromium)
find_program(ORTHONET_CHROMEDRIVER chromedriver)
find_program(ORTHONET_CONSOLE_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT TARGET orthonet-console OR NOT TARGET orthonet_python OR NOT ORTHONET_CHROMIUM OR
   NOT ORTHONET_CHROMEDRIVER OR NOT ORTHONET_CONSOLE_PYTHON)
  message(WARNING "orthonet-console, the Python client, chromium or chromium-driver missing: "
                  "no browser test of the console")
  return()
endif()
execute_process(COMMAND ${ORTHONET_CONSOLE_PYTHON} -c "import selenium, grpc"
                RESULT_VARIABLE _no_selenium OUTPUT_QUIET ERROR_QUIET)
if(NOT _no_selenium EQUAL 0)
  message(WARNING "python3-selenium missing: no browser test of the console")
  return()
endif()
add_test(NAME console_in_a_browser
  COMMAND env PYTHONPATH=${ORTHONET_PYTHON_DIR} ${ORTHONET_CONSOLE_PYTHON}
    ${CMAKE_CURRENT_SOURCE_DIR}/console_test.py $<TARGET_FILE:orthonetd>
    $<TARGET_FILE:orthonet-console> ${ORTHONET_SHARED_DIR})
set_tests_properties(console_in_a_browser PROPERTIES LABELS integration TIMEOUT 300)
