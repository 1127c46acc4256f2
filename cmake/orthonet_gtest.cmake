# orthonet_gtest_suites(TARGET [EACH_CASE] [LABELS l...] [TIMEOUT seconds-per-test]
#                       [ENVIRONMENT v...])
#
# Registers a gtest executable's tests with ctest, one ctest test per gtest suite
# (`--gtest_filter=Suite.*`, named after the executable without orthonet_ and _tests:
# `integration/DaemonTest`), listed after each link as gtest_discover_tests lists them. A process of
# its own per test case costs the dynamic loader's start of about 200 libraries (PCL's I/O with
# VTK, OpenCV's codecs with GDAL) before a test runs: 0.3 s of CPU in the release tree, 0.7 s
# under ASan, while most unit tests take milliseconds (docs/results/build.md). The TSan and
# valgrind phases already ran each suite in one process. -DORTHONET_CTEST_PER_TEST=ON registers
# every test case on its own instead (`integration/DaemonTest.Case`, for `ctest -R`); EACH_CASE
# does so always, for an executable whose cases need a fresh process each.
#
# TIMEOUT is per test case (300 s unless given). LABELS and ENVIRONMENT are lists, kept as lists
# (gtest_discover_tests' PROPERTIES flattens `LABELS "unit;eval"` into a property named eval).
option(ORTHONET_CTEST_PER_TEST "ctest runs each gtest test case in a process of its own" OFF)

function(orthonet_gtest_suites target)
  cmake_parse_arguments(PARSE_ARGV 1 arg "EACH_CASE" "TIMEOUT" "LABELS;ENVIRONMENT")
  if(NOT arg_TIMEOUT)
    set(arg_TIMEOUT 300)
  endif()
  set(each_case OFF)
  if(ORTHONET_CTEST_PER_TEST OR arg_EACH_CASE)
    set(each_case ON)
  endif()
  string(REGEX REPLACE "^orthonet_" "" prefix "${target}")
  string(REGEX REPLACE "_tests$" "" prefix "${prefix}")
  set(args_file "${CMAKE_CURRENT_BINARY_DIR}/${target}_suite_args.cmake")
  set(ctest_file "${CMAKE_CURRENT_BINARY_DIR}/${target}_suites.cmake")
  file(WRITE "${args_file}"
    "set(PREFIX [==[${prefix}]==])\n"
    "set(WORKING_DIRECTORY [==[${CMAKE_CURRENT_BINARY_DIR}]==])\n"
    "set(LABELS [==[${arg_LABELS}]==])\n"
    "set(TIMEOUT ${arg_TIMEOUT})\n"
    "set(ENVIRONMENT [==[${arg_ENVIRONMENT}]==])\n")
  # The lister's hash and EACH_CASE in its command line: changing either relinks and lists again.
  set(lister "${PROJECT_SOURCE_DIR}/cmake/orthonet_gtest_list_suites.cmake")
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${lister}")
  file(MD5 "${lister}" lister_hash)
  add_custom_command(TARGET ${target} POST_BUILD
    BYPRODUCTS "${ctest_file}"
    COMMAND "${CMAKE_COMMAND}" -D "LISTER_HASH=${lister_hash}" -D "EACH_CASE=${each_case}"
            -D "TEST_EXECUTABLE=$<TARGET_FILE:${target}>"
            -D "CTEST_FILE=${ctest_file}" -D "ARGS_FILE=${args_file}"
            -P "${lister}"
    VERBATIM)
  set(include_file "${CMAKE_CURRENT_BINARY_DIR}/${target}_include.cmake")
  file(WRITE "${include_file}"
    "if(EXISTS [==[${ctest_file}]==])\n"
    "  include([==[${ctest_file}]==])\n"
    "else()\n"
    "  add_test([==[${prefix}_NOT_BUILT]==] [==[${target}_NOT_BUILT]==])\n"
    "endif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${include_file}")
endfunction()
