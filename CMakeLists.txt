cmake_minimum_required(VERSION 3.18)
project(ddpd VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
add_compile_options(-Wall -Wextra -Wpedantic)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.2 REQUIRED)
find_package(spdlog REQUIRED)

# Solver core: models, costs, solvers. Depends on Eigen only; no I/O.
add_library(ddpd_core
  src/ddpd/models/cstr.cpp
  src/ddpd/models/euler_discretization.cpp
  src/ddpd/models/linear_delayed.cpp
  src/ddpd/models/quadratic_window_cost.cpp
  src/ddpd/model/problem.cpp
  src/ddpd/solver/options.cpp
  src/ddpd/solver/trajectory.cpp
  src/ddpd/solver/rollout.cpp
  src/ddpd/solver/structured_backward_pass.cpp
  src/ddpd/solver/dense_backward_pass.cpp
  src/ddpd/solver/solver.cpp
  src/ddpd/sim/closed_loop_policy.cpp
  src/ddpd/sim/monte_carlo.cpp
)
target_include_directories(ddpd_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
find_package(Threads REQUIRED)
target_link_libraries(ddpd_core PUBLIC Eigen3::Eigen Threads::Threads)

# Config, registry and result writers: YAML/JSON/CSV around the core.
add_library(ddpd_io
  src/ddpd/io/config_error.cpp
  src/ddpd/io/yaml_reader.cpp
  src/ddpd/io/problem_config.cpp
  src/ddpd/io/problem_builder.cpp
  src/ddpd/io/controls_csv.cpp
  src/ddpd/io/number_format.cpp
  src/ddpd/io/result_writer.cpp
  src/ddpd/io/output_directory.cpp
  src/ddpd/io/policy_file.cpp
  src/ddpd/io/simulation_writer.cpp
)
target_include_directories(ddpd_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(ddpd_io PUBLIC ddpd_core yaml-cpp nlohmann_json::nlohmann_json)

add_executable(ddpd apps/ddpd/main.cpp apps/ddpd/solve_command.cpp apps/ddpd/simulate_command.cpp
  apps/ddpd/progress_printer.cpp)
target_link_libraries(ddpd PRIVATE ddpd_io CLI11::CLI11 spdlog::spdlog)
target_compile_definitions(ddpd PRIVATE DDPD_VERSION="${PROJECT_VERSION}")

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
