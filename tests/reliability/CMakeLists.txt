# The reliability tier: ctest -L reliability.
set(ORTHONET_DAEMON_TEST_LABEL reliability)
# Crash campaign (SIGKILL under concurrent teaching): CI-sized by default, see the file's header.
orthonet_daemon_test(orthonet_crash_campaign crash_campaign_test.cpp
  orthonet_client orthonet_evaluation SQLite::SQLite3)
# 50+ malformed and hostile requests against the real daemon.
orthonet_daemon_test(orthonet_bad_input_catalogue bad_input_catalogue_test.cpp orthonet_client)
# 8 clients mixing every write for a bounded time.
orthonet_daemon_test(orthonet_stress stress_test.cpp orthonet_client orthonet_evaluation)
# 64 clients against the real CNN: bounded queue, RESOURCE_EXHAUSTED, deadlines, peak RSS.
orthonet_daemon_test(orthonet_overload overload_test.cpp orthonet_client orthonet_evaluation)
# A full disk (file size limit): clear Teach errors, RAM = disk, Recognize keeps working.
orthonet_daemon_test(orthonet_disk_full disk_full_test.cpp orthonet_client orthonet_evaluation)
# A memory the daemon may not write: refused at start-up, or served with read_only = true.
orthonet_daemon_test(orthonet_read_only_database read_only_database_test.cpp orthonet_client
  orthonet_evaluation)
