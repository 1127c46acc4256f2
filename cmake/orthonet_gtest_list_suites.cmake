# Build-time half of orthonet_gtest_suites() (cmake/orthonet_gtest.cmake), run as
#   cmake -D TEST_EXECUTABLE=... -D CTEST_FILE=... -D ARGS_FILE=... -D EACH_CASE=ON|OFF
#         -P orthonet_gtest_list_suites.cmake
# Asks the gtest executable for its tests (--gtest_list_tests) and writes CTEST_FILE, the ctest
# tests that run them: one per gtest suite (`--gtest_filter=Suite.*`, named PREFIX/Suite, its
# timeout the suite's count of cases times TIMEOUT, at most 1500 s or TIMEOUT where that is more),
# or with EACH_CASE one per case (PREFIX/Suite.Case, TIMEOUT each). ARGS_FILE (written at
# configure time) sets PREFIX, WORKING_DIRECTORY, LABELS, TIMEOUT and ENVIRONMENT.
cmake_minimum_required(VERSION 3.25)
include("${ARGS_FILE}")

# A listing runs no test: under ThreadSanitizer, what Debian's libraries do at load (OpenNI2's
# mutexes) must not fail it when the tree is built without tests/run.sh's TSAN_OPTIONS.
set(ENV{TSAN_OPTIONS} "$ENV{TSAN_OPTIONS} report_bugs=0")
execute_process(COMMAND "${TEST_EXECUTABLE}" --gtest_list_tests
                WORKING_DIRECTORY "${WORKING_DIRECTORY}"
                OUTPUT_VARIABLE listing ERROR_VARIABLE listing_errors RESULT_VARIABLE status
                TIMEOUT 60)
if(NOT status EQUAL 0)
  message(FATAL_ERROR "${TEST_EXECUTABLE} --gtest_list_tests failed (${status}):\n"
                      "${listing}${listing_errors}")
endif()

# The listing: "Suite." lines (perhaps "  # TypeParam = ..." after), then "  Test" lines (perhaps
# "  # GetParam() = ..."). Disabled suites and tests are left out, as gtest runs none of them.
set(suites "")
string(REPLACE ";" "\\;" listing "${listing}")
string(REPLACE "\n" ";" lines "${listing}")
set(suite "")
foreach(line IN LISTS lines)
  if(line MATCHES "^([^ #][^ ]*)\\.( .*)?$")
    set(suite "${CMAKE_MATCH_1}")
    if(suite MATCHES "(^|/)DISABLED_")
      set(suite "")
    endif()
  elseif(line MATCHES "^  ([^ ]+)" AND NOT suite STREQUAL "")
    set(case "${CMAKE_MATCH_1}")  # (the next MATCHES clears CMAKE_MATCH_1)
    if(NOT case MATCHES "^DISABLED_")
      if(NOT DEFINED cases_${suite})
        list(APPEND suites "${suite}")
      endif()
      list(APPEND cases_${suite} "${case}")
    endif()
  endif()
endforeach()
if(suites STREQUAL "")
  message(FATAL_ERROR "${TEST_EXECUTABLE} lists no tests")
endif()

set(out "")
# One ctest test: NAME runs the cases FILTER selects, within TIMEOUT seconds.
macro(add_one name filter timeout)
  string(APPEND out
    "add_test([==[${PREFIX}/${name}]==] [==[${TEST_EXECUTABLE}]==] "
    "[==[--gtest_filter=${filter}]==])\n"
    "set_tests_properties([==[${PREFIX}/${name}]==] PROPERTIES "
    "WORKING_DIRECTORY [==[${WORKING_DIRECTORY}]==] LABELS [==[${LABELS}]==] TIMEOUT ${timeout}")
  if(NOT ENVIRONMENT STREQUAL "")
    string(APPEND out " ENVIRONMENT [==[${ENVIRONMENT}]==]")
  endif()
endmacro()
foreach(suite IN LISTS suites)
  if(EACH_CASE)
    foreach(case IN LISTS cases_${suite})
      add_one("${suite}.${case}" "${suite}.${case}" ${TIMEOUT})
      # A skipped case (GTEST_SKIP) is reported as skipped, as gtest_discover_tests does; a
      # suite's run is not, since its other cases may have passed or failed.
      string(APPEND out " SKIP_REGULAR_EXPRESSION [==[\\[  SKIPPED \\]]==])\n")
    endforeach()
    continue()
  endif()
  # A safety net, not a budget: no more than ctest's own default of 1500 s unless one case may
  # take longer.
  list(LENGTH cases_${suite} count)
  math(EXPR timeout "${TIMEOUT} * ${count}")
  if(timeout GREATER 1500)
    set(timeout 1500)
  endif()
  if(timeout LESS TIMEOUT)
    set(timeout ${TIMEOUT})
  endif()
  add_one("${suite}" "${suite}.*" ${timeout})
  string(APPEND out ")\n")
endforeach()
file(WRITE "${CTEST_FILE}" "${out}")
