cmake_minimum_required(VERSION 3.25)
project(dynoflow VERSION 0.1.0 LANGUAGES CXX)

# dynoflow: visual SLAM for dynamic scenes. One library target per module under src/dynoflow/<module>/
# (alias dynoflow::<module>), one `dynoflow` executable, tests colocated with the code they test.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(DYNOFLOW_BUILD_TESTS "Build the unit and integration tests" ON)
option(DYNOFLOW_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(DYNOFLOW_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

if(DYNOFLOW_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs calib3d features2d flann video optflow dnn)
find_package(Ceres 2.1 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(TBB REQUIRED)

include(cmake/DynoflowModule.cmake)

if(DYNOFLOW_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  enable_testing()
  add_subdirectory(tests/support)
endif()

# Modules, in dependency order (dependencies point downward only).
add_subdirectory(src/dynoflow/common)
add_subdirectory(src/dynoflow/geometry)
add_subdirectory(src/dynoflow/io)
add_subdirectory(src/dynoflow/flow)
add_subdirectory(src/dynoflow/synth)
add_subdirectory(src/dynoflow/eval)
add_subdirectory(src/dynoflow/perception)
add_subdirectory(src/dynoflow/tracking)
add_subdirectory(src/dynoflow/optimization)
add_subdirectory(src/dynoflow/odometry)
add_subdirectory(src/dynoflow/pipeline)
add_subdirectory(apps)

if(DYNOFLOW_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(DYNOFLOW_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

# Installable package: find_package(dynoflow) after cmake --install.
include(CMakePackageConfigHelpers)
include(GNUInstallDirs)
install(DIRECTORY src/dynoflow DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.h"
        PATTERN "*_test.h" EXCLUDE)
install(EXPORT dynoflowTargets NAMESPACE dynoflow:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/dynoflow)
configure_package_config_file(cmake/dynoflowConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/dynoflowConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/dynoflow)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/dynoflowConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/dynoflowConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/dynoflowConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/dynoflow)
