# SPDX-License-Identifier: BSD-3-Clause
# The examples, built against an installed ddpd as any other project would:
#   cmake -S examples -B build-examples -DCMAKE_PREFIX_PATH=/where/ddpd/is/installed
#   cmake --build build-examples && build-examples/embed_solver
cmake_minimum_required(VERSION 3.18)
project(ddpd_examples LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(ddpd 0.1 REQUIRED)

# A model and a cost written in C++, solved by Delayed DDP.
add_executable(embed_solver embed_solver.cpp)
target_link_libraries(embed_solver PRIVATE ddpd::core)

# A ddpd YAML problem loaded and solved in-process.
add_executable(load_and_solve load_and_solve.cpp)
target_link_libraries(load_and_solve PRIVATE ddpd::config)
