# nasmc's compiled core used from C++ without Python: the paper's controller on robots/two_link.urdf.
#
#   cmake -S examples/cpp -B build/example -DCMAKE_PREFIX_PATH="$(python -m cmeel cmake)"
#   cmake --build build/example
#   build/example/paper_run robots/two_link.urdf
#
# CMAKE_PREFIX_PATH is the `pin` wheel's cmeel prefix (Pinocchio, Boost, urdfdom), with the
# packages cmeel-eigen and cmeel-urdfdom-headers installed into the same environment.
#
# Your own project does the same: copy this file and paper_run.cpp anywhere, and point
# NASMC_SOURCE_DIR at nasmc's source tree (-DNASMC_SOURCE_DIR=/path/to/nasmc); the core is then
# built as part of your project (target nasmc_core, C++17, Eigen and Pinocchio only).
cmake_minimum_required(VERSION 3.18)
project(nasmc_paper_run LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

set(NASMC_SOURCE_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../.." CACHE PATH "nasmc's source tree (it holds cpp/)")
if(NOT EXISTS "${NASMC_SOURCE_DIR}/cpp/CMakeLists.txt")
  message(FATAL_ERROR "NASMC_SOURCE_DIR=${NASMC_SOURCE_DIR} holds no cpp/CMakeLists.txt: "
                      "pass -DNASMC_SOURCE_DIR=/path/to/nasmc (the folder with cpp/ and robots/)")
endif()

find_package(pinocchio REQUIRED CONFIG)
add_subdirectory("${NASMC_SOURCE_DIR}/cpp" nasmc_core EXCLUDE_FROM_ALL)

add_executable(paper_run paper_run.cpp)
# The core and Pinocchio only; pinocchio_parsers brings the URDF parser (urdfdom).
target_link_libraries(paper_run PRIVATE nasmc_core pinocchio::pinocchio_parsers)
