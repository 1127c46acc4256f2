# The daemon suites, one executable (run one with --gtest_filter=Fixture.*):
# - DaemonTest: teach/recognize/restart, SIGKILL durability, bad input, memory management;
# - OperationsTest: many clients, two daemons on one file, Backup, systemd notifications;
# - SensorInputTest: what a robot sends: depth images, ROS PointCloud2, real Kinect views,
#   objects never taught, bad sensor input;
# - SceneTest: whole frames: real mOSD scenes, depth images, teaching a scene's object by
#   view_id, bad scenes;
# - TracksTest: views of one object answering together, Teach by track, a restart, a moving
#   camera's scene objects keeping their ids, bad poses;
# - FleetTest: a fleet on PostgreSQL: three daemons on one real server the suite starts,
#   read-your-writes, retries across daemons, the server stopped and killed under load, daemons
#   killed, copies;
# - LimitsTest: limits, deadlines, the Unix socket, health Watch;
# - SecurityTest: tokens with roles, TLS, mutual TLS (certificates made with the openssl tool);
# - OpenEndedDaemonTest: the open-ended teacher in process and through a live daemon, same seed,
#   same run.
orthonet_daemon_test(orthonet_integration_tests
  SOURCES daemon_test.cpp operations_test.cpp sensor_input_test.cpp scene_test.cpp tracks_test.cpp
          fleet_test.cpp limits_test.cpp security_test.cpp open_ended_test.cpp
  LINK orthonet_client orthonet_evaluation orthonet_daemon_agent)
# The trained classifier head: training, deciding, edits, restarts, --reencode, bad requests.
# Under ASan, LeakSanitizer's exit-time tracer crashes ("Tracer caught signal 11") on a bogus
# dynamic-TLS range in a daemon that dlopen'ed the libtorch module and also links libpq's
# dependencies (seen in ReencodeRetrainsTheHeadAsItWasTrained, 3 runs of 3): leak checking is off
# for this suite's processes there; ASan's and UBSan's checks of memory errors stay on. So it
# keeps an executable of its own.
if(ORTHONET_SANITIZE)
  set(ORTHONET_DAEMON_TEST_ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1")
endif()
orthonet_daemon_test(orthonet_classifier_head_tests SOURCES classifier_head_test.cpp
  LINK orthonet_client orthonet_evaluation)
unset(ORTHONET_DAEMON_TEST_ENVIRONMENT)

# The client suites below run the weight-free GOOD (--encoder good): they test the clients, not the
# descriptor. The README walkthrough runs the daemon's default, the CNN.
# The orthonet CLI: bulk import, folders, memory edits, exit statuses.
add_test(NAME cli_against_daemon
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/with_daemon.sh $<TARGET_FILE:orthonetd> --encoder good --
    ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:orthonet> @TARGET@ ${ORTHONET_SHARED_DIR})
set_tests_properties(cli_against_daemon PROPERTIES LABELS integration TIMEOUT 120)

# A client nobody here wrote: Node @grpc/grpc-js + grpc-js-reflection-client, through reflection
# only (stands in for grpcurl). Needs `npm ci` in tests/node (done by .ci/run).
find_program(NODE_EXECUTABLE node)
if(NODE_EXECUTABLE AND EXISTS ${PROJECT_SOURCE_DIR}/tests/node/node_modules)
  add_test(NAME node_reflection_client
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/with_daemon.sh $<TARGET_FILE:orthonetd> --encoder good --
      ${NODE_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/node/reflection_client.js @TARGET@
      ${ORTHONET_SHARED_DIR}/datasets/modelnet10/chair/test/chair_0890.pcd
      ${ORTHONET_SHARED_DIR}/datasets/modelnet10/table/test/table_0393.pcd)
  set_tests_properties(node_reflection_client PROPERTIES LABELS integration TIMEOUT 120)
  # Every `sh grpcurl` block of README.md (its one example) and of docs/api.md (the walkthrough),
  # run verbatim against a fresh daemon through a grpcurl-compatible client on the same reflection
  # library, once with lowerCamelCase and once with proto JSON field names, and what each block
  # prints is compared with the output the page shows for it: the docs cannot drift.
  add_test(NAME readme_grpcurl_examples
    COMMAND ${PROJECT_SOURCE_DIR}/tests/node/readme_examples.sh $<TARGET_FILE:orthonetd>
      ${PROJECT_SOURCE_DIR}/README.md ${ORTHONET_SHARED_DIR})
  set_tests_properties(readme_grpcurl_examples PROPERTIES LABELS integration TIMEOUT 240)
  add_test(NAME api_grpcurl_examples
    COMMAND ${PROJECT_SOURCE_DIR}/tests/node/readme_examples.sh $<TARGET_FILE:orthonetd>
      ${PROJECT_SOURCE_DIR}/docs/api.md ${ORTHONET_SHARED_DIR})
  set_tests_properties(api_grpcurl_examples PROPERTIES LABELS integration TIMEOUT 240)
  # The comparison of printed and documented outputs, on made-up pages that must pass or fail.
  add_test(NAME documented_output_comparison
    COMMAND python3 ${PROJECT_SOURCE_DIR}/tests/node/documented_output_test.py)
  set_tests_properties(documented_output_comparison PROPERTIES LABELS unit TIMEOUT 60)
else()
  message(WARNING "node or tests/node/node_modules missing: run 'npm ci --prefix tests/node' to "
                  "enable the reflection-client test")
endif()

# The Python client (client/python) on Debian's python3-grpcio, against a fresh daemon. Debian's
# interpreter on purpose: the client is meant for the packaged grpcio, not a pip one.
find_program(ORTHONET_DEBIAN_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(TARGET orthonet_python AND ORTHONET_DEBIAN_PYTHON)
  execute_process(COMMAND ${ORTHONET_DEBIAN_PYTHON} -c "import grpc, google.protobuf"
                  RESULT_VARIABLE _no_grpcio OUTPUT_QUIET ERROR_QUIET)
  if(_no_grpcio EQUAL 0)
    add_test(NAME python_client
      COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/with_daemon.sh $<TARGET_FILE:orthonetd> --encoder good --
        env PYTHONPATH=${ORTHONET_PYTHON_DIR} ${ORTHONET_DEBIAN_PYTHON}
        ${PROJECT_SOURCE_DIR}/tests/python/client_test.py @TARGET@ ${ORTHONET_SHARED_DIR})
    set_tests_properties(python_client PROPERTIES LABELS integration TIMEOUT 120)
  else()
    message(WARNING "python3-grpcio / python3-protobuf missing: no Python client test")
  endif()
endif()
