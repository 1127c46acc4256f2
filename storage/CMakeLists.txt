# orthonet_storage: the learned memory on disk (SQLite). Knows nothing of gRPC.
add_library(orthonet_storage src/database.cpp)
target_include_directories(orthonet_storage PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(orthonet_storage
  PUBLIC orthonet_core
  PRIVATE orthonet_warnings SQLite::SQLite3)
set_target_properties(orthonet_storage PROPERTIES POSITION_INDEPENDENT_CODE ON)
