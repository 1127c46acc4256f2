cmake_minimum_required(VERSION 3.22)
# C is enabled as well as CXX: PCL's CMake config probes VTK/MPI, which need a C compiler on Debian 12.
project(orthonet VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(ORTHONET_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(ORTHONET_BUILD_TESTS "Build the test suite" ON)

if(ORTHONET_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Warnings are errors on our own code only (third-party headers come in as SYSTEM includes).
add_library(orthonet_warnings INTERFACE)
target_compile_options(orthonet_warnings INTERFACE -Wall -Wextra -Werror)

find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(PCL 1.10 REQUIRED COMPONENTS common io features kdtree search)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc dnn imgcodecs)
find_package(SQLite3 REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(spdlog REQUIRED)
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)

add_subdirectory(proto)
add_subdirectory(core)
add_subdirectory(storage)
add_subdirectory(client)
add_subdirectory(server)
get_filename_component(ORTHONET_SHARED_DIR_DEFAULT "${PROJECT_SOURCE_DIR}/../shared" ABSOLUTE)
add_subdirectory(tools/eval)
add_subdirectory(tools/bench)

if(ORTHONET_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
