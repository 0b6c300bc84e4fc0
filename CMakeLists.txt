cmake_minimum_required(VERSION 3.20)

if(DEFINED SKBUILD_PROJECT_VERSION)
  set(_rfppo_version "${SKBUILD_PROJECT_VERSION}")
else()
  set(_rfppo_version "0.1.0")
endif()
project(rfppo VERSION ${_rfppo_version} LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Tests are built for a standalone CMake build; a pip build turns them on only when asked
# (tools/test.sh passes -DBUILD_TESTING=ON so that one build serves pip and ctest).
if(SKBUILD AND NOT DEFINED BUILD_TESTING)
  set(BUILD_TESTING OFF CACHE BOOL "Build the GoogleTest unit tests")
endif()
include(CTest)
option(RFPPO_BUILD_PYTHON "Build the pybind11 module rfppo._core" ON)
set(RFPPO_SANITIZE "" CACHE STRING "Sanitizers for the C++ build, e.g. address,undefined (empty: none)")
if(RFPPO_SANITIZE)
  add_compile_options(-fsanitize=${RFPPO_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${RFPPO_SANITIZE})
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(RfppoDependencies)

# ---------------------------------------------------------------- core library
find_package(nlohmann_json 3 REQUIRED)  # Debian's nlohmann-json3-dev (header-only): the threats' JSON
add_library(rfppo_core STATIC
  cpp/src/geo_frame.cpp
  cpp/src/terrain.cpp
  cpp/src/dem.cpp
  cpp/src/file_io.cpp
  cpp/src/threat.cpp
  cpp/src/threat_json.cpp
  cpp/src/radar.cpp
  cpp/src/radar_site.cpp
  cpp/src/radar_coverage.cpp
  cpp/src/radar_site_file.cpp
  cpp/src/radar_site_network.cpp
  cpp/src/corridor_grid.cpp
  cpp/src/site_corridor.cpp
  cpp/src/terrain_corridor.cpp
  cpp/src/acmi.cpp
  cpp/src/wind.cpp
  cpp/src/terrain_error.cpp
  cpp/src/route_plan.cpp
  cpp/src/route_file.cpp
  cpp/src/fluid_field.cpp
  cpp/src/aircraft.cpp
  cpp/src/aircraft_presets.cpp
  cpp/src/performance.cpp
  cpp/src/obstacle_guard.cpp
  cpp/src/scenario.cpp
  cpp/src/air_defence_sites.cpp
  cpp/src/lowest_profile.cpp
  cpp/src/flight_metric_table.cpp
  cpp/src/flight.cpp
  cpp/src/safety_filter.cpp
  cpp/src/reward.cpp
  cpp/src/action_map.cpp
  cpp/src/env_config.cpp
  cpp/src/observation.cpp
  cpp/src/reward_assembly.cpp
  cpp/src/batch_env.cpp
  cpp/src/episode_replay.cpp
  cpp/src/dense_network.cpp
  cpp/src/gaussian_policy.cpp
  cpp/src/policy_file.cpp
  cpp/src/policy_pilot.cpp
  cpp/src/mission.cpp
  cpp/src/rollout.cpp
  cpp/src/md_rrt_star.cpp
  cpp/src/ompl_baseline.cpp
  cpp/src/key_point_judge.cpp
  cpp/src/step_timing.cpp
  cpp/src/versions.cpp)
add_library(rfppo::core ALIAS rfppo_core)
# The rollout's dense layers: let the compiler fuse multiply-adds (ISO mode turns that off).
set_source_files_properties(cpp/src/dense_network.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=fast")
target_include_directories(rfppo_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/cpp/include>)
target_link_libraries(rfppo_core
  PUBLIC Eigen3::Eigen Threads::Threads rfppo::ompl
  PRIVATE GDAL::GDAL nlohmann_json::nlohmann_json)
set_target_properties(rfppo_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_definitions(rfppo_core PUBLIC RFPPO_VERSION="${PROJECT_VERSION}")
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(rfppo_core PRIVATE -Wall -Wextra -Wpedantic)
endif()

# ---------------------------------------------------------------- command-line tools
add_executable(rfppo-dem-info cpp/apps/dem_info.cpp)
target_link_libraries(rfppo-dem-info PRIVATE rfppo_core)
add_executable(rfppo-plan cpp/apps/rfppo_plan.cpp)
target_link_libraries(rfppo-plan PRIVATE rfppo_core nlohmann_json::nlohmann_json)
if(SKBUILD)
  install(TARGETS rfppo-dem-info rfppo-plan DESTINATION "${SKBUILD_SCRIPTS_DIR}")
else()
  install(TARGETS rfppo-dem-info rfppo-plan DESTINATION bin)
endif()

# ---------------------------------------------------------------- Python module
if(RFPPO_BUILD_PYTHON)
  find_package(Python 3.11 COMPONENTS Interpreter Development.Module)
  if(Python_FOUND AND NOT pybind11_DIR)
    execute_process(COMMAND "${Python_EXECUTABLE}" -m pybind11 --cmakedir
      OUTPUT_VARIABLE _pybind11_dir OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
    if(_pybind11_dir)
      set(pybind11_DIR "${_pybind11_dir}" CACHE PATH "pybind11 CMake directory")
    endif()
  endif()
  find_package(pybind11 CONFIG QUIET)
  if(Python_FOUND AND pybind11_FOUND)
    pybind11_add_module(_core
      cpp/bindings/module.cpp
      cpp/bindings/terrain_bindings.cpp
      cpp/bindings/physics_bindings.cpp
      cpp/bindings/env_bindings.cpp
      cpp/bindings/planner_bindings.cpp
      cpp/bindings/policy_bindings.cpp
      cpp/bindings/radar_site_bindings.cpp)
    target_link_libraries(_core PRIVATE rfppo_core)
    target_compile_definitions(_core PRIVATE RFPPO_VERSION_INFO="${PROJECT_VERSION}")
    install(TARGETS _core DESTINATION rfppo)
  else()
    message(WARNING "rfppo: Python or pybind11 not found; the module rfppo._core is not built")
  endif()
endif()

# ---------------------------------------------------------------- the C++ API example
option(RFPPO_BUILD_EXAMPLES "Build examples/ (the C++ API in one page)" ON)
if(RFPPO_BUILD_EXAMPLES)
  add_executable(rfppo-example-fly examples/fly_policy.cpp)
  target_link_libraries(rfppo-example-fly PRIVATE rfppo::core)
endif()

# ---------------------------------------------------------------- tests
if(BUILD_TESTING)
  find_package(GTest REQUIRED)
  add_executable(rfppo_tests
    tests/cpp/test_terrain.cpp
    tests/cpp/test_geo_frame.cpp
    tests/cpp/test_dem.cpp
    tests/cpp/test_physics.cpp
    tests/cpp/test_action_smoothing.cpp
    tests/cpp/test_batch_env.cpp
    tests/cpp/test_reward.cpp
    tests/cpp/test_performance.cpp
    tests/cpp/test_terrain_following.cpp
    tests/cpp/test_md_rrt_star.cpp
    tests/cpp/test_rollout.cpp
    tests/cpp/test_safety_filter.cpp
    tests/cpp/test_policy_file.cpp
    tests/cpp/test_file_io.cpp
    tests/cpp/test_air_defence_sites.cpp
    tests/cpp/test_lowest_profile.cpp
    tests/cpp/test_terrain_escape.cpp
    tests/cpp/test_radar_sites.cpp
    tests/cpp/test_terrain_corridor.cpp
    tests/cpp/test_track_coasting.cpp
    tests/cpp/test_routes.cpp
    tests/cpp/test_wind.cpp
    tests/cpp/test_real_world_errors.cpp)
  target_link_libraries(rfppo_tests PRIVATE rfppo_core GTest::gtest GTest::gtest_main)
  target_compile_definitions(rfppo_tests PRIVATE
    RFPPO_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/tests/data"
    RFPPO_PACKAGE_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/python/rfppo/data")
  include(GoogleTest)
  gtest_discover_tests(rfppo_tests DISCOVERY_TIMEOUT 60)
  if(RFPPO_BUILD_EXAMPLES)  # the example flies the shipped policy on a test seed and reaches the goal
    add_test(NAME Example.FliesTheShippedPolicyToTheGoal
             COMMAND rfppo-example-fly "${CMAKE_CURRENT_SOURCE_DIR}/python/rfppo/data/pyrenees_srtm3.tif"
                     "${CMAKE_CURRENT_SOURCE_DIR}/python/rfppo/data/policy.safetensors" 1000000)
  endif()
endif()
