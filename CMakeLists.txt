# nasmc's compiled core (cpp/) and its Python extension nasmc.compiled._core (nanobind), built by
# scikit-build-core for `pip install .`.
#
# Without a C++ compiler the package installs without the extension (a CMake warning says so, and
# nasmc warns at run time that simulate() takes the reference NumPy path); set the environment
# variable NASMC_REQUIRE_CORE=1 to make a missing compiler an error instead. Either the whole
# extension is installed or none of it: a failed compilation fails the install.
cmake_minimum_required(VERSION 3.18)
project(nasmc LANGUAGES NONE)

# Data files the package reads from its own folder (hatchling's force-include, before).
install(FILES robots/two_link.urdf DESTINATION nasmc/robots)
install(FILES benchmarks/numpy_port.py DESTINATION nasmc/_benchmarks)

include(CheckLanguage)
check_language(CXX)
if(NOT CMAKE_CXX_COMPILER)
  if("$ENV{NASMC_REQUIRE_CORE}" STREQUAL "1")
    message(FATAL_ERROR "nasmc: no C++ compiler found, and NASMC_REQUIRE_CORE=1 requires the compiled core. "
                        "Install g++ (or clang++) and retry.")
  endif()
  message(WARNING "nasmc: no C++ compiler found: installing WITHOUT the compiled core. simulate() will use "
                  "the reference NumPy path (several times slower); install g++ and reinstall for the fast path.")
  return()
endif()
enable_language(CXX)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(Python 3.11 REQUIRED COMPONENTS Interpreter Development.Module)

# The `pin` wheel's cmeel prefix holds Pinocchio, Boost and (with cmeel-eigen) Eigen's CMake configs.
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c "import cmeel; print(cmeel.__path__[0] + '.prefix')"
  OUTPUT_VARIABLE NASMC_CMEEL_PREFIX OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
execute_process(
  COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
  OUTPUT_VARIABLE NASMC_NANOBIND_DIR OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
list(APPEND CMAKE_PREFIX_PATH "${NASMC_CMEEL_PREFIX}" "${NASMC_NANOBIND_DIR}")
find_package(nanobind CONFIG REQUIRED)

add_subdirectory(cpp)

nanobind_add_module(_core NB_STATIC cpp/src/bindings.cpp)
target_link_libraries(_core PRIVATE nasmc_serialization nasmc_core)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(_core PRIVATE -Wall -Wextra -Wpedantic)
endif()
# At run time libpinocchio_default.so is found in the `pin` wheel's prefix beside nasmc in
# site-packages ($ORIGIN is site-packages/nasmc/compiled); nasmc also imports pinocchio first.
set_target_properties(_core PROPERTIES INSTALL_RPATH "$ORIGIN/../../cmeel.prefix/lib")
install(TARGETS _core LIBRARY DESTINATION nasmc/compiled)
