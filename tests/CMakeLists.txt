find_package(Catch2 2 REQUIRED)
include(Catch)

add_library(ddpd_catch_main STATIC catch_main.cpp)
target_link_libraries(ddpd_catch_main PUBLIC Catch2::Catch2)

# Every tests/test_*.cpp is one executable; its TEST_CASEs are registered with CTest one by one.
# Files named test_io_*.cpp also link the I/O layer.
# Extra compile options for the tests' own sources only. The instrumented build
# (scripts/build_instrumented.sh) passes -O0: those sources are set-up and assertions (the
# computations they check run in the libraries, which keep the build's -O1), and at -O0 they
# compile in about half the time, which the CI time budget needs.
set(DDPD_TEST_COMPILE_OPTIONS "" CACHE STRING "Extra compile options for the test sources")
target_compile_options(ddpd_catch_main PRIVATE ${DDPD_TEST_COMPILE_OPTIONS})

file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(source ${test_sources})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ddpd_core ddpd_catch_main)
  target_compile_options(${name} PRIVATE ${DDPD_TEST_COMPILE_OPTIONS})
  if(name MATCHES "^test_io_")
    target_link_libraries(${name} PRIVATE ddpd_io)
  endif()
  target_compile_definitions(${name} PRIVATE
    DDPD_SOURCE_DIR="${PROJECT_SOURCE_DIR}" DDPD_BINARY="$<TARGET_FILE:ddpd>")
  add_dependencies(${name} ddpd)  # the CLI tests run it: never an out-of-date binary
  catch_discover_tests(${name} TEST_PREFIX "${name}: ")
endforeach()

# Benchmarks: executables that print tables (never pass/fail tests, not registered with CTest).
add_executable(bench_expression bench_expression.cpp)
target_link_libraries(bench_expression PRIVATE ddpd_core)
