find_package(GTest REQUIRED)
include(${PROJECT_SOURCE_DIR}/cmake/orthonet_gtest.cmake)

# The tests' own code needs no optimisation nor full debug information: its heavy work runs in
# the libraries it links (built as the configuration says, -O1 in the sanitizer trees). -O0 and
# line tables (what a failure's stack trace prints) compile a gtest file in about half the time
# of -O1 (docs/results/build.md). Appended, so they override the configuration's flags for these
# files only.
if(CMAKE_BUILD_TYPE STREQUAL "RelWithDebInfo" OR CMAKE_BUILD_TYPE STREQUAL "Release")
  add_compile_options(-O0 -g1)
endif()

set(ORTHONET_SHARED_DIR "${ORTHONET_SHARED_DIR_DEFAULT}" CACHE PATH
    "shared/ folder with models, datasets and golden vectors")

# The configured paths are compiled into one small file (build_paths.cpp), not into every test
# source: they differ between clones, and the compiler cache hashes definitions.
add_library(orthonet_test_support STATIC support/build_paths.cpp)
target_include_directories(orthonet_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(orthonet_test_support PRIVATE orthonet_warnings)
set_source_files_properties(support/build_paths.cpp PROPERTIES COMPILE_DEFINITIONS
  "ORTHONET_SHARED_DIR=\"${ORTHONET_SHARED_DIR}\";ORTHONETD_BUILT=\"$<TARGET_FILE:orthonetd>\"")

# gtest suites that start the real orthonetd (testing::OrthonetdPath()) and talk to it:
#   orthonet_daemon_test(NAME SOURCES a_test.cpp ... LINK libraries...)
# Several suites share one executable so that a unity batch parses gRPC's, gtest's and the
# client's headers once for all of them (docs/results/build.md); ctest runs each suite in a
# process of its own (`ctest -R integration/DaemonTest`, or `--gtest_filter=DaemonTest.*`).
function(orthonet_daemon_test name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "" "SOURCES;LINK")
  add_executable(${name} ${arg_SOURCES})
  target_link_libraries(${name} PRIVATE ${arg_LINK} orthonet_test_support GTest::gtest_main
                                        GTest::gmock)
  add_dependencies(${name} orthonetd)
  # ORTHONET_DAEMON_TEST_LABEL (set in the calling folder): the tier, integration by default.
  if(NOT ORTHONET_DAEMON_TEST_LABEL)
    set(ORTHONET_DAEMON_TEST_LABEL integration)
  endif()
  # ORTHONET_DAEMON_TEST_ENVIRONMENT (set around one call): an environment for that executable.
  orthonet_gtest_suites(${name} LABELS ${ORTHONET_DAEMON_TEST_LABEL} TIMEOUT 300
                        ENVIRONMENT ${ORTHONET_DAEMON_TEST_ENVIRONMENT})
endfunction()

add_subdirectory(core)
add_subdirectory(client)
add_subdirectory(storage)
add_subdirectory(server)
add_subdirectory(integration)
add_subdirectory(console)
add_subdirectory(accuracy)
add_subdirectory(eval)
add_subdirectory(reliability)
add_subdirectory(deploy)
