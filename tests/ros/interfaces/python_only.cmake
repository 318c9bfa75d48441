# Included after find_package(rosidl_default_generators): the peers that use these interfaces are
# rclpy (and the Rust node, with its own types), which load the C type supports and the Python
# bindings only, so the C++ generators and type supports (about half of each package's build)
# are left out of rosidl_generate_interfaces' extensions.
set(_tql_kept_generators)
foreach(_extension ${AMENT_EXTENSIONS_rosidl_generate_idl_interfaces})
  if(NOT _extension MATCHES "_cpp:")
    list(APPEND _tql_kept_generators "${_extension}")
  endif()
endforeach()
set(AMENT_EXTENSIONS_rosidl_generate_idl_interfaces ${_tql_kept_generators})
