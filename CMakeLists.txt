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

# ccache in front of the compilers where it is installed, set up so that a clone in another
# folder hits what this one compiled: paths under the checkout are hashed relative to it
# (base_dir), the build folder is not hashed (hash_dir), and -ffile-prefix-map takes the
# checkout's path out of the debug information and __FILE__. Each tree logs its own hits to
# ccache-stats.log (tests/run.sh prints them). A machine without ccache compiles directly.
option(ORTHONET_CCACHE "Compile through ccache where it is installed" ON)
find_program(ORTHONET_CCACHE_PROGRAM ccache)
if(ORTHONET_CCACHE AND ORTHONET_CCACHE_PROGRAM AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(_orthonet_ccache ${CMAKE_COMMAND} -E env CCACHE_BASEDIR=${PROJECT_SOURCE_DIR}
      CCACHE_NOHASHDIR=1 CCACHE_STATSLOG=${PROJECT_BINARY_DIR}/ccache-stats.log
      ${ORTHONET_CCACHE_PROGRAM})
  set(CMAKE_C_COMPILER_LAUNCHER ${_orthonet_ccache})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${_orthonet_ccache})
  add_compile_options(-ffile-prefix-map=${PROJECT_SOURCE_DIR}/=)
endif()

option(ORTHONET_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(ORTHONET_TSAN "Build with ThreadSanitizer (not together with ORTHONET_SANITIZE)" OFF)
option(ORTHONET_BUILD_TESTS "Build the test suite" ON)
option(ORTHONET_BUILD_BENCHMARKS "Build tools/bench (no test uses them; sanitizer trees skip them)" ON)
option(ORTHONET_FUZZ "Build only core and its libFuzzer targets (tests/fuzz); needs clang" OFF)
# LLVM's lld links a binary with debug information many times faster than GNU ld (the figures
# are in the commit that added this): over the three trees CI builds, that is minutes. GNU ld
# where lld is missing.
option(ORTHONET_USE_LLD "Link with lld (Debian package lld) when the compiler can use it" ON)
if(ORTHONET_USE_LLD)
  include(CheckLinkerFlag)
  check_linker_flag(CXX -fuse-ld=lld ORTHONET_HAVE_LLD)
  if(ORTHONET_HAVE_LLD)
    add_link_options(-fuse-ld=lld)
  endif()
endif()

if(ORTHONET_TSAN)
  if(ORTHONET_SANITIZE)
    message(FATAL_ERROR "ORTHONET_TSAN and ORTHONET_SANITIZE cannot be combined")
  endif()
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()
# Eigen takes malloc as 16-byte aligned (glibc's, and ASan's) except when it sees ASan: then it
# allocates with a hand-made alignment that only its own free undoes. Debian's PCL was built
# without ASan, and the std::vector<pcl::PointXYZ> code that PCL calls may be our copy of it, so a
# cloud PCL resizes (a convex hull's) was allocated one way and freed the other. Our code keeps
# the libraries' ABI.
set(ORTHONET_EIGEN_AS_LIBRARIES -DEIGEN_MALLOC_ALREADY_ALIGNED=1)
if(ORTHONET_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
                      ${ORTHONET_EIGEN_AS_LIBRARIES})
  add_link_options(-fsanitize=address,undefined)
endif()

include(cmake/orthonet_unity.cmake)

# Warnings are errors on our own code only (third-party headers come in as SYSTEM includes).
add_library(orthonet_warnings INTERFACE)
target_compile_options(orthonet_warnings INTERFACE -Wall -Wextra -Werror)

include(GNUInstallDirs)

find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(PCL 1.10 REQUIRED COMPONENTS common io features filters kdtree search segmentation surface)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc dnn imgcodecs rgbd)
# PNG files of view images (core/include/orthonet/core/images/png.h) and the CLI's scene pictures:
# far cheaper to load than OpenCV's imgcodecs (docs/results/build.md).
find_package(PNG REQUIRED)
find_package(JPEG REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(PostgreSQL REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(spdlog REQUIRED)
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
# libtorch trains and runs the descriptor classifier (core/src/classifier/; chosen by
# measurement, docs/results/trained_classifier.md). Not needed by the fuzz tree.
if(NOT ORTHONET_FUZZ)
  find_package(Torch REQUIRED)
endif()

if(ORTHONET_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "ORTHONET_FUZZ needs clang: -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang")
  endif()
  # Coverage feedback and ASan+UBSan on our code; the fuzz targets link libFuzzer's main.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      ${ORTHONET_EIGEN_AS_LIBRARIES})
  add_link_options(-fsanitize=address,undefined)
  add_subdirectory(core)
  add_subdirectory(tests/fuzz)
  orthonet_unity_build(${PROJECT_SOURCE_DIR})
  return()
endif()

add_subdirectory(proto)
add_subdirectory(core)
add_subdirectory(storage)
add_subdirectory(client)
add_subdirectory(server)
get_filename_component(ORTHONET_SHARED_DIR_DEFAULT "${PROJECT_SOURCE_DIR}/../shared" ABSOLUTE)
add_subdirectory(tools/eval)
# The model in the build tree, install rules and the Debian packages (cpack -G DEB).
add_subdirectory(deploy)
if(ORTHONET_BUILD_BENCHMARKS)
  add_subdirectory(tools/bench)
endif()

if(ORTHONET_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# Last, when every target is known: ORTHONET_UNITY_BUILD batches their sources.
orthonet_unity_build(${PROJECT_SOURCE_DIR})
