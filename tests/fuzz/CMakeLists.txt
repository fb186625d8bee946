# SPDX-License-Identifier: BSD-3-Clause
# libFuzzer targets, one per tests/fuzz/fuzz_*.cpp (configured only with -DDDPD_FUZZ=ON, which
# also instruments the libraries). scripts/fuzz.sh builds and runs them.
file(GLOB fuzz_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(source ${fuzz_sources})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ddpd_config)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endforeach()
