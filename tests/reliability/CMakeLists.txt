# The reliability tier: ctest -L reliability.
set(ORTHONET_DAEMON_TEST_LABEL reliability)
# One executable (run one suite with --gtest_filter=Fixture.*):
# - CrashCampaign: SIGKILL under concurrent teaching, CI-sized by default (see the file's header);
# - BadInputCatalogue: 50+ malformed and hostile requests against the real daemon;
# - Stress: 8 clients mixing every write for a bounded time;
# - Overload: 64 clients against the real CNN: bounded queue, RESOURCE_EXHAUSTED, deadlines,
#   peak RSS;
# - DiskFull: a full disk (file size limit): clear Teach errors, RAM = disk, Recognize keeps
#   working;
# - ReadOnlyDatabase: a memory the daemon may not write: refused at start-up, or served with
#   read_only = true.
orthonet_daemon_test(orthonet_reliability_tests
  SOURCES crash_campaign_test.cpp bad_input_catalogue_test.cpp stress_test.cpp overload_test.cpp
          disk_full_test.cpp read_only_database_test.cpp
  LINK orthonet_client orthonet_evaluation SQLite::SQLite3)
