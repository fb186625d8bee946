# SPDX-License-Identifier: BSD-3-Clause
cmake_minimum_required(VERSION 3.18)
project(ddpd VERSION 0.1.0 LANGUAGES CXX)
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
add_compile_options(-Wall -Wextra -Wpedantic)

# Opt-in instrumented builds (scripts/test.sh and scripts/fuzz.sh use them; docs/validation.md).
# Both leave the default build untouched.
# DDPD_SANITIZE: ASan + UBSan on every target; any undefined behaviour aborts
# (-fno-sanitize-recover), so a test that hits it fails instead of printing and passing.
# DDPD_FUZZ (clang only, implies DDPD_SANITIZE): coverage instrumentation for libFuzzer on
# every target (-fsanitize=fuzzer-no-link; scripts/build_instrumented.sh leaves it and UBSan out
# of the tests' own sources, see tests/CMakeLists.txt), so one build serves both the sanitized
# suite and the fuzzers, and the targets of tests/fuzz.
option(DDPD_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(DDPD_FUZZ "Also build the libFuzzer targets of tests/fuzz (needs clang)" OFF)
if(DDPD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "DDPD_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  set(DDPD_SANITIZE ON)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(DDPD_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# DDPD_NATIVE: compile for the vector ISA of the build machine (-march=native: AVX2, FMA, AVX-512
# where the CPU has them). Eigen's products then use the wide registers and FMA (the RNN
# swing-up's 129-square products, training's GEMMs); the binary may not start on an older CPU.
# Off by default so that a plain configure gives a portable x86-64 build; scripts/setup.sh
# turns it on. Results may differ in the last bits between an ISA and another (FMA rounds
# once); each build is deterministic, so byte-identity checks compare builds of one kind.
option(DDPD_NATIVE "Compile for the build machine's CPU (-march=native)" OFF)
if(DDPD_NATIVE)
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-march=native DDPD_HAS_MARCH_NATIVE)
  if(NOT DDPD_HAS_MARCH_NATIVE)
    message(FATAL_ERROR "DDPD_NATIVE: ${CMAKE_CXX_COMPILER} does not accept -march=native")
  endif()
  add_compile_options(-march=native)
  # g++ 12 warns "may be used uninitialized" inside its own avx512fintrin.h for every Eigen
  # product compiled with AVX-512 (GCC bug 105593, fixed in 13): about 2,300 lines per build that
  # bury real warnings. Only there: other compilers and portable builds keep the warning.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    add_compile_options(-Wno-maybe-uninitialized)
  endif()
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.2 REQUIRED)
find_package(spdlog REQUIRED)
find_package(Threads REQUIRED)

# DDPD_STATIC: link the executable statically (libc, libm, libstdc++, libgcc and yaml-cpp from
# Debian's .a files; spdlog and fmt, which Debian ships only as shared libraries, header-only).
# A paper-size solve takes a few milliseconds, and a dynamically linked process spends about as
# long again in the loader (relocations and symbol lookups of five shared libraries) and in the
# page faults of mapping them (docs/performance.md, process start). Off by default: a plain
# configure links against the shared libraries like any Debian program; scripts/setup.sh turns
# it on. The tests stay dynamically linked (they use the same static yaml-cpp and header-only
# spdlog, so they run the same code).
option(DDPD_STATIC "Link the ddpd executable statically (yaml-cpp, libstdc++, glibc; spdlog/fmt header-only)" OFF)
if(DDPD_STATIC AND DDPD_SANITIZE)
  message(FATAL_ERROR "DDPD_STATIC cannot be combined with DDPD_SANITIZE/DDPD_FUZZ (the sanitizers' runtimes are shared)")
endif()
if(DDPD_STATIC)
  find_library(DDPD_YAML_CPP_ARCHIVE NAMES libyaml-cpp.a)
  if(NOT DDPD_YAML_CPP_ARCHIVE)
    message(FATAL_ERROR "DDPD_STATIC: libyaml-cpp.a not found (Debian's libyaml-cpp-dev has it)")
  endif()
  add_library(ddpd_yaml_cpp STATIC IMPORTED)
  # Debian's yaml-cpp target names only the .so (its headers are in the default include path).
  set_target_properties(ddpd_yaml_cpp PROPERTIES IMPORTED_LOCATION ${DDPD_YAML_CPP_ARCHIVE})
  # Debian's spdlog::spdlog_header_only still links the shared fmt::fmt; this one uses
  # fmt::fmt-header-only (FMT_HEADER_ONLY) instead.
  add_library(ddpd_spdlog INTERFACE)
  get_target_property(ddpd_spdlog_includes spdlog::spdlog_header_only INTERFACE_INCLUDE_DIRECTORIES)
  target_include_directories(ddpd_spdlog SYSTEM INTERFACE ${ddpd_spdlog_includes})
  target_compile_definitions(ddpd_spdlog INTERFACE SPDLOG_FMT_EXTERNAL)
  target_link_libraries(ddpd_spdlog INTERFACE fmt::fmt-header-only Threads::Threads)
  set(ddpd_yaml_cpp_target ddpd_yaml_cpp)
  set(ddpd_spdlog_target ddpd_spdlog)
else()
  set(ddpd_yaml_cpp_target yaml-cpp)
  set(ddpd_spdlog_target spdlog::spdlog)
endif()

# Every .cpp under these folders belongs to the target: adding a file needs no edit here.
file(GLOB ddpd_core_sources CONFIGURE_DEPENDS
  src/ddpd/core/*.cpp src/ddpd/model/*.cpp src/ddpd/models/*.cpp src/ddpd/solver/*.cpp
  src/ddpd/sim/*.cpp src/ddpd/train/*.cpp src/ddpd/plants/*.cpp src/ddpd/expr/*.cpp
  src/ddpd/constraints/*.cpp)
file(GLOB ddpd_config_sources CONFIGURE_DEPENDS src/ddpd/config/*.cpp src/ddpd/config/registry/*.cpp
  src/ddpd/config/registry/model_types/*.cpp src/ddpd/config/registry/cost_types/*.cpp
  src/ddpd/formats/*.cpp src/ddpd/output/*.cpp)
file(GLOB ddpd_commands_sources CONFIGURE_DEPENDS src/ddpd/commands/*.cpp)
file(GLOB ddpd_app_sources CONFIGURE_DEPENDS apps/ddpd/*.cpp)

# Solver core: models, costs, solvers, simulation, training. Depends on Eigen only; no I/O.
add_library(ddpd_core ${ddpd_core_sources})
# The trainer's tanh loop (RnnFastTanh) clamps |x| with a compare that may raise FE_INVALID on
# a NaN; g++ if-converts it, and so vectorises the loop for SSE2 too, only when told that the
# floating-point exception flags do not matter (ddpd never reads them). Values are unchanged.
set_source_files_properties(src/ddpd/models/rnn_forward.cpp PROPERTIES COMPILE_OPTIONS -fno-trapping-math)
# Public headers in include/ (installed), private ones in src/ (for the project's own targets
# only), the generated ddpd/version.hpp in the build tree.
target_include_directories(ddpd_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/src>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(ddpd_core PUBLIC Eigen3::Eigen Threads::Threads)
# The ABI must not follow the ISA flags. Eigen sizes its heap alignment (and so how it frees a
# matrix) and the alignment of fixed-size members from the vector ISA it is compiled for: 16
# bytes for SSE2, 32 for AVX, 64 for AVX-512. A program built with plain -O2 freeing a matrix the
# library allocated under -march=native (or the other way round) crashed. Both are pinned to the
# largest value here, for the library and, through this PUBLIC definition (and ddpd.pc), for
# every program that uses its headers; ddpd/core/window.hpp refuses to compile with any other.
# 64 is what an AVX-512 build chooses by itself, so native builds on such machines compile
# exactly the code they did before; SSE2 and AVX builds only over-align.
target_compile_definitions(ddpd_core PUBLIC EIGEN_MAX_ALIGN_BYTES=64 EIGEN_MAX_STATIC_ALIGN_BYTES=64)
set_target_properties(ddpd_core PROPERTIES EXPORT_NAME core)
add_library(ddpd::core ALIAS ddpd_core)
configure_file(cmake/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/include/ddpd/version.hpp @ONLY)

# The I/O layer around the core: config reading and the registries (config/), file formats
# (formats/) and staged output directories with the result writers (output/).
add_library(ddpd_config ${ddpd_config_sources})
# DDPD_STATIC links the static yaml-cpp archive into this build's executable; an installed
# ddpd::config uses the yaml-cpp package's target.
target_link_libraries(ddpd_config PUBLIC ddpd_core $<BUILD_INTERFACE:${ddpd_yaml_cpp_target}>
                      $<INSTALL_INTERFACE:yaml-cpp> nlohmann_json::nlohmann_json)
set_target_properties(ddpd_config PROPERTIES EXPORT_NAME config)
add_library(ddpd::config ALIAS ddpd_config)

# The subcommands' bodies (read, call the library, write, report), usable without the CLI.
add_library(ddpd_commands ${ddpd_commands_sources})
target_link_libraries(ddpd_commands PUBLIC ddpd_config ${ddpd_spdlog_target})
target_compile_definitions(ddpd_commands PUBLIC DDPD_VERSION="${PROJECT_VERSION}")

# The executable: flags (CLI11), a call into ddpd_commands, the exit code.
add_executable(ddpd ${ddpd_app_sources})
target_link_libraries(ddpd PRIVATE ddpd_commands CLI11::CLI11)
if(DDPD_STATIC)
  target_link_options(ddpd PRIVATE -static)
endif()
# Rewrite the executable in one sequential copy after linking. The linker writes it in scattered
# pieces, which leaves its page-cache pages small; a file written front to back is cached in
# large folios (Linux 6.x, ext4 here), and every fresh process of a binary just built maps its
# code faster: `ddpd check configs/cstr_paper.yaml` relinked by hand against its own copy, three
# runs of 41 interleaved rounds: 5.76 / 7.00 / 6.96 ms -> 5.05 / 5.97 / 5.83 ms (2026-12-15;
# docs/performance.md, process start). Same bytes, same name: the copy is renamed over it, so a running ddpd
# keeps its file. cp, not `cmake -E copy`: that one writes 8191-byte pieces and gains nothing.
if(CMAKE_HOST_UNIX)
  add_custom_command(TARGET ddpd POST_BUILD
    COMMAND cp $<TARGET_FILE:ddpd> $<TARGET_FILE:ddpd>.rewrite
    COMMAND ${CMAKE_COMMAND} -E rename $<TARGET_FILE:ddpd>.rewrite $<TARGET_FILE:ddpd>
    VERBATIM)
endif()

# cmake --install: the libraries, the public headers, the executable, a CMake package
# (find_package(ddpd) -> ddpd::core, ddpd::config) and a pkg-config file (ddpd.pc).
install(TARGETS ddpd_core ddpd_config EXPORT ddpdTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS ddpd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/include/ddpd/version.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/ddpd)
set(ddpd_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/ddpd)
install(EXPORT ddpdTargets NAMESPACE ddpd:: DESTINATION ${ddpd_cmake_dir})
configure_package_config_file(cmake/ddpdConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/ddpdConfig.cmake
                              INSTALL_DESTINATION ${ddpd_cmake_dir})
# 0.x: a minor version may change the API, so only the same minor version is compatible.
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/ddpdConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/ddpdConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/ddpdConfigVersion.cmake
        DESTINATION ${ddpd_cmake_dir})
file(RELATIVE_PATH ddpd_pc_to_prefix ${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR}/pkgconfig
     ${CMAKE_INSTALL_PREFIX})
string(REGEX REPLACE "/$" "" ddpd_pc_to_prefix "${ddpd_pc_to_prefix}")
configure_file(cmake/ddpd.pc.in ${CMAKE_CURRENT_BINARY_DIR}/ddpd.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/ddpd.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
if(DDPD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
