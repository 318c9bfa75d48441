# colcon / ament_cmake build of tql_planner: generates tql_planner/msg/PlannerStatus from msg/ and
# builds and installs the node with cargo, so that `ros2 run tql_planner tql_planner_node` works.
# The tests build the package with this same file (launch_scripts/setup_interfaces.sh), with
# TQL_PLANNER_CARGO_TARGET_DIR pointing at the project's own target/ so cargo reuses that build.
cmake_minimum_required(VERSION 3.16)
project(tql_planner)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/PlannerStatus.msg"
  DEPENDENCIES builtin_interfaces
)

option(TQL_PLANNER_BUILD_NODE "Build and install tql_planner_node with cargo" ON)
set(TQL_PLANNER_CARGO_TARGET_DIR "${CMAKE_CURRENT_BINARY_DIR}/cargo"
  CACHE PATH "cargo --target-dir for the node's build")
set(TQL_PLANNER_SOURCE_DIR "${CMAKE_CURRENT_SOURCE_DIR}"
  CACHE PATH "the crate's root (Cargo.toml, config/)")

# Binaries built already (the test script's `cargo test` build) are installed as they are:
# another `cargo build --bins` would compile the dependencies again with other features.
set(TQL_PLANNER_PREBUILT_BIN_DIR ""
  CACHE PATH "a directory holding tql_planner_node and tql_planner to install instead of building them")

if(TQL_PLANNER_BUILD_NODE)
  if(TQL_PLANNER_PREBUILT_BIN_DIR)
    set(BIN_DIR "${TQL_PLANNER_PREBUILT_BIN_DIR}")
  else()
    find_program(CARGO cargo REQUIRED)
    set(BIN_DIR "${TQL_PLANNER_CARGO_TARGET_DIR}/release")
    add_custom_target(tql_planner_cargo ALL
      COMMAND ${CARGO} build --release --locked --bins
        --manifest-path "${TQL_PLANNER_SOURCE_DIR}/Cargo.toml"
        --target-dir "${TQL_PLANNER_CARGO_TARGET_DIR}"
      WORKING_DIRECTORY "${TQL_PLANNER_SOURCE_DIR}"
      COMMENT "cargo build --release (tql_planner_node, tql_planner)"
      USES_TERMINAL)
  endif()
  install(PROGRAMS "${BIN_DIR}/tql_planner_node" "${BIN_DIR}/tql_planner"
    DESTINATION lib/${PROJECT_NAME})
endif()
install(DIRECTORY "${TQL_PLANNER_SOURCE_DIR}/config/" DESTINATION share/${PROJECT_NAME}/config)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
