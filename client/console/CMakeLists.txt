# orthonet-console: a small web server on loopback that serves one page (page/, embedded in the
# binary: nothing is fetched from the internet) and turns its requests into calls of the C++
# client library. Debian's libcpp-httplib-dev serves HTTP.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPP_HTTPLIB IMPORTED_TARGET cpp-httplib)
find_package(nlohmann_json 3 REQUIRED)
if(NOT CPP_HTTPLIB_FOUND)
  message(WARNING "cpp-httplib not found (package libcpp-httplib-dev): no orthonet-console")
  return()
endif()

set(_page_files ${CMAKE_CURRENT_SOURCE_DIR}/page/index.html ${CMAKE_CURRENT_SOURCE_DIR}/page/console.js
                ${CMAKE_CURRENT_SOURCE_DIR}/page/console.css)
set(_page_cpp ${CMAKE_CURRENT_BINARY_DIR}/page_files.cpp)
add_custom_command(OUTPUT ${_page_cpp}
  COMMAND ${CMAKE_COMMAND} "-DFILES=${_page_files}" -DOUT=${_page_cpp}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_page.cmake
  DEPENDS ${_page_files} ${CMAKE_CURRENT_SOURCE_DIR}/embed_page.cmake
  COMMENT "embedding the console's page"
  VERBATIM)

add_executable(orthonet-console main.cpp console_flags.cpp console_server.cpp frame_upload.cpp
                                status_reply.cpp ${_page_cpp})
target_include_directories(orthonet-console PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(orthonet-console PRIVATE orthonet_client orthonet_scene_picture
  orthonet_warnings PkgConfig::CPP_HTTPLIB nlohmann_json::nlohmann_json OpenSSL::Crypto
  opencv_imgcodecs opencv_imgproc)
target_compile_definitions(orthonet-console PRIVATE ORTHONET_VERSION="${PROJECT_VERSION}")
install(TARGETS orthonet-console RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)
