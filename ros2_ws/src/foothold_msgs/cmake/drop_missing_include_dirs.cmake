# Drop non-existent entries from the INTERFACE_INCLUDE_DIRECTORIES of imported targets.
# The ROS 2 Jazzy wheels on PyPI carry include paths of their build machine; CMake's
# generate step refuses targets that name missing directories. Generator expressions
# are kept as they are.
function(foothold_drop_missing_include_dirs)
  get_property(targets DIRECTORY PROPERTY IMPORTED_TARGETS)
  foreach(target IN LISTS targets)
    get_target_property(dirs ${target} INTERFACE_INCLUDE_DIRECTORIES)
    if(NOT dirs)
      continue()
    endif()
    set(kept "")
    foreach(dir IN LISTS dirs)
      if(dir MATCHES "\\$<" OR EXISTS "${dir}")
        list(APPEND kept "${dir}")
      endif()
    endforeach()
    set_target_properties(${target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${kept}")
  endforeach()
endfunction()
