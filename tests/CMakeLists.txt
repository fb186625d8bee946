# SPDX-License-Identifier: BSD-3-Clause
find_package(Catch2 2 REQUIRED)
include(Catch)

# The tests, by folder; every test_*.cpp is one executable whose TEST_CASEs are registered with
# CTest one by one, linked by its folder's rule:
#   unit/       one piece of the library each (ddpd_core); unit/config/ the I/O layer's
#               pieces (ddpd_config)
#   reference/  the solver and the models against independent references (dense augmented-state
#               DDP, exact LQ solutions, central differences): ddpd_core only
#   expr/       the expression engine's delays (dead time, fractional and varying delays)
#               against hand-made equivalents and central differences (ddpd_core)
#   constraints/ constrained solves (augmented Lagrangian) against independent references: a
#               first-order certificate of their own, exact QP solutions, the unconstrained
#               solve; library and configs (ddpd_config)
#   cli/        the ddpd executable run as a user runs it (and the Python/shell checks of the
#               scripts, the docs and the installed package)
#   expr/       the expression models' features end to end (library and ddpd executable)
#   support/    headers the tests share; fuzz/ the libFuzzer targets
# Catch2's main() is Debian's prebuilt libCatch2WithMain.a: compiling CATCH_CONFIG_MAIN ourselves
# took 65 s (gcc -O2) and 78 s (the instrumented build) on a loaded 2-core machine, the longest
# single file of either build.
#
# Extra compile options for the tests' own sources only. The instrumented build
# (scripts/build_instrumented.sh) passes -O0 and leaves UBSan and the fuzzer's coverage out of
# them (ASan stays): those sources are set-up and assertions, the computations they check run
# in the libraries, which keep every sanitizer and the build's -O1. Measured on test_box_ddp.cpp
# (load 3): 30 s with all of it, 16 s without UBSan and coverage; the CI time budget needs it.
set(DDPD_TEST_COMPILE_OPTIONS "" CACHE STRING "Extra compile options for the test sources")

# A case that cannot run here (an allocator, a tool or a limit this machine lacks) calls
# DDPD_SKIP (support/skip.hpp), which prints this marker: CTest then counts it as skipped.
set(ddpd_skip_marker "DDPD_SKIP: ")

function(ddpd_add_test_folder folder)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/test_*.cpp)
  foreach(source ${sources})
    get_filename_component(name ${source} NAME_WE)
    add_executable(${name} ${source})
    target_link_libraries(${name} PRIVATE ${ARGN} Catch2::Catch2WithMain)
    target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
    target_compile_options(${name} PRIVATE ${DDPD_TEST_COMPILE_OPTIONS})
    target_compile_definitions(${name} PRIVATE
      DDPD_SOURCE_DIR="${PROJECT_SOURCE_DIR}" DDPD_BINARY="$<TARGET_FILE:ddpd>")
    add_dependencies(${name} ddpd)  # the CLI tests run it: never an out-of-date binary
    if(name STREQUAL "test_heap_prefault")  # a piece of the executable, not of a library
      target_sources(${name} PRIVATE ${PROJECT_SOURCE_DIR}/apps/ddpd/heap_prefault.cpp)
    endif()
    catch_discover_tests(${name} TEST_PREFIX "${name}: "
                         PROPERTIES SKIP_REGULAR_EXPRESSION "${ddpd_skip_marker}")
  endforeach()
endfunction()
ddpd_add_test_folder(unit ddpd_core)
ddpd_add_test_folder(unit/config ddpd_config)
ddpd_add_test_folder(reference ddpd_core)
ddpd_add_test_folder(constraints ddpd_config)
ddpd_add_test_folder(cli ddpd_config)
ddpd_add_test_folder(expr ddpd_config)  # expression models: delays and integrators

# The scripts, the README and docs/ as a user meets them: Python and shell checks on the
# built ddpd. Debian's python3 has python3-matplotlib (scripts/setup.sh installs it).
find_program(DDPD_TEST_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT DDPD_TEST_PYTHON)
  find_program(DDPD_TEST_PYTHON python3)
endif()
set(ddpd_script_checks ${CMAKE_CURRENT_SOURCE_DIR}/scripts)
add_test(NAME scripts_check_plot
         COMMAND ${DDPD_TEST_PYTHON} ${ddpd_script_checks}/check_plot.py $<TARGET_FILE:ddpd> ${PROJECT_SOURCE_DIR})
add_test(NAME scripts_check_sweep
         COMMAND bash ${ddpd_script_checks}/check_sweep.sh $<TARGET_FILE:ddpd> ${PROJECT_SOURCE_DIR})
add_test(NAME scripts_check_reproduce
         COMMAND bash ${ddpd_script_checks}/check_reproduce.sh $<TARGET_FILE:ddpd> ${PROJECT_SOURCE_DIR})
add_test(NAME scripts_check_readme
         COMMAND ${DDPD_TEST_PYTHON} ${ddpd_script_checks}/check_readme.py $<TARGET_FILE:ddpd> ${PROJECT_SOURCE_DIR})
# Dead time: native against hand-made shift states, simulate and mpc (PyYAML: scripts/setup.sh).
add_test(NAME scripts_check_dead_time
         COMMAND ${DDPD_TEST_PYTHON} ${ddpd_script_checks}/check_dead_time.py $<TARGET_FILE:ddpd> ${PROJECT_SOURCE_DIR})
# Every shell block of README.md and docs/ marked runnable, run; links, README length, no diary.
add_test(NAME scripts_check_docs
         COMMAND ${DDPD_TEST_PYTHON} ${ddpd_script_checks}/check_docs.py $<TARGET_FILE:ddpd> ${PROJECT_SOURCE_DIR})
set_tests_properties(scripts_check_plot scripts_check_sweep scripts_check_reproduce scripts_check_readme scripts_check_docs scripts_check_dead_time
                     PROPERTIES ENVIRONMENT "PYTHON=${DDPD_TEST_PYTHON}")
# Every C++ file formatted as .clang-format says.
add_test(NAME format_check COMMAND bash ${ddpd_script_checks}/check_format.sh ${PROJECT_SOURCE_DIR})
# The installed package built against from outside (examples/), with plain and native flags.
# Not in the sanitized build: its libraries need the sanitizer runtimes that a plain consumer
# does not link.
if(NOT DDPD_SANITIZE)
  add_test(NAME package_consumer
           COMMAND bash ${ddpd_script_checks}/check_package.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
endif()
# reproduce_cstr.sh runs the paper's experiments and draws 26 figures: 22 s measured alone on a
# loaded 2-core machine, 40 s inside the suite (load average 5-6). `ctest -LE slow` skips it.
set_tests_properties(scripts_check_reproduce PROPERTIES LABELS slow)

# Benchmarks: executables that print tables (never pass/fail tests, not registered with CTest).
# Not built by default in the sanitized build (timings there mean nothing; 20 s of its compile).
add_executable(bench_expression bench_expression.cpp)
target_link_libraries(bench_expression PRIVATE ddpd_core)
target_include_directories(bench_expression PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
if(DDPD_SANITIZE)
  set_target_properties(bench_expression PROPERTIES EXCLUDE_FROM_ALL ON)
endif()
