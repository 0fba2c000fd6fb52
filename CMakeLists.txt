cmake_minimum_required(VERSION 3.25)
project(fdem VERSION 0.1.0 LANGUAGES C)

# ---- options -------------------------------------------------------------
option(FDEM_NATIVE     "Optimize for this CPU (-march=native; OFF: a portable x86-64 binary)" ON)
option(FDEM_OPENMP     "Parallel time step with OpenMP"                     ON)
option(FDEM_SANITIZE   "Build everything with AddressSanitizer + UBSan"     OFF)
option(FDEM_WERROR     "Treat warnings as errors (CI)"                      OFF)
option(FDEM_FUZZ       "Build the libFuzzer targets (clang)"                OFF)
option(FDEM_TSAN       "Build with ThreadSanitizer (the server; use with FDEM_OPENMP=OFF)" OFF)
option(FDEM_MPI        "Domain decomposition over MPI ranks (on when an MPI is found)" ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_C_VISIBILITY_PRESET hidden)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# POSIX and M_PI from the C library headers.
add_compile_definitions(_GNU_SOURCE)

# Same bits on every thread count and build: no fused multiply-add contraction
# (it changes rounding depending on what the compiler decides to fuse), and no
# errno from sqrt so that sqrt vectorizes, and no trapping math so that a
# divide on one branch of a select may run in every SIMD lane (values unchanged:
# both only drop side effects the code never reads).
add_compile_options(-Wall -Wextra -Wshadow -Wvla -Wpointer-arith -Wstrict-prototypes
                    -Wmissing-prototypes -Wformat=2 -Wundef -Wcast-align
                    -ffp-contract=off -fno-math-errno -fno-trapping-math)
if(FDEM_WERROR)
  add_compile_options(-Werror)
endif()
if(CMAKE_BUILD_TYPE MATCHES "Rel")
  add_compile_options(-O3)
endif()
if(FDEM_NATIVE)
  add_compile_options(-march=native)
endif()
if(NOT FDEM_OPENMP)
  add_compile_options(-Wno-unknown-pragmas) # the omp pragmas stay, serial
endif()
if(FDEM_TSAN)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()
if(FDEM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# ---- dependencies (Debian 12 packages, see deploy/install-deps.sh) ---------
find_package(PkgConfig REQUIRED)
pkg_check_modules(CJSON REQUIRED IMPORTED_TARGET libcjson)
pkg_check_modules(HDF5 REQUIRED IMPORTED_TARGET hdf5)
find_library(GMSH_LIBRARY NAMES gmsh REQUIRED)
find_path(GMSH_INCLUDE_DIR NAMES gmshc.h REQUIRED)
find_library(METIS_LIBRARY NAMES metis REQUIRED) # the domain decomposition's partitioner
find_path(METIS_INCLUDE_DIR NAMES metis.h REQUIRED)
find_package(Threads REQUIRED)
if(FDEM_OPENMP)
  find_package(OpenMP REQUIRED COMPONENTS C)
endif()
if(FDEM_MPI)
  find_package(MPI COMPONENTS C)
  if(NOT MPI_C_FOUND)
    message(WARNING "FDEM_MPI: no MPI found (deploy/install-deps.sh installs Debian's OpenMPI): building without it")
    set(FDEM_MPI OFF)
  endif()
endif()

# Install locations (cmake --install, deploy/install.sh): bin/ for fdem and
# fdemd, share/fdemd/ for what fdemd serves (server/CMakeLists.txt).
include(GNUInstallDirs)

add_subdirectory(core)
if(EXISTS ${CMAKE_SOURCE_DIR}/server/CMakeLists.txt)
  add_subdirectory(server)
endif()

enable_testing()
add_subdirectory(tests)
