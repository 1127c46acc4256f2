# orthonet_storage: the learned memory on disk. Knows nothing of gRPC. The daemon and the tools
# see MemoryStore (include/); src/sql/ holds the memory's rules once (SqlMemoryStore) over a
# dialect, and src/sqlite/ and src/postgres/ are the backends: each a dialect plus what only it
# does (opening, waiting for changes, backups).
add_library(orthonet_storage
  src/change_log.cpp
  src/memory_copy.cpp
  src/memory_store.cpp
  src/store_rules.cpp
  src/postgres/pg_connection.cpp
  src/postgres/postgres_dialect.cpp
  src/postgres/postgres_open.cpp
  src/postgres/postgres_store.cpp
  src/sql/sql_dialect.cpp
  src/sql/sql_memory_copy.cpp
  src/sql/sql_memory_reads.cpp
  src/sql/sql_memory_store.cpp
  src/sql/sql_schema.cpp
  src/sqlite/sqlite_dialect.cpp
  src/sqlite/sqlite_files.cpp
  src/sqlite/sqlite_open.cpp
  src/sqlite/sqlite_schema.cpp
  src/sqlite/sqlite_statement.cpp
  src/sqlite/sqlite_store.cpp)
target_include_directories(orthonet_storage PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                            PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(orthonet_storage
  PUBLIC orthonet_core
  PRIVATE orthonet_warnings SQLite::SQLite3 PostgreSQL::PostgreSQL)
set_target_properties(orthonet_storage PROPERTIES POSITION_INDEPENDENT_CODE ON)
