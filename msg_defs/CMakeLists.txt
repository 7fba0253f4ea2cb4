cmake_minimum_required(VERSION 3.8)
project(eneat_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)

# ROS 2 from PyPI wheels (see shared/notes/ros-jazzy-from-pypi.md, pitfall 1): the wheels'
# exported CMake targets name the include dirs of the machine that built them
# (/opt/python/cp311-cp311/include/python3.11 and a numpy include dir under it). They do not
# exist here, so CMake's generate step fails. Find this interpreter's own Python and NumPy and
# point every imported target that names /opt/python/ at them. A real Jazzy install has no
# such paths, so there this block changes nothing.
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module NumPy)

function(eneat_remap_wheel_include_dirs)
  get_property(_targets DIRECTORY PROPERTY IMPORTED_TARGETS)
  foreach(_target IN LISTS _targets)
    get_target_property(_dirs ${_target} INTERFACE_INCLUDE_DIRECTORIES)
    if(NOT _dirs OR NOT _dirs MATCHES "/opt/python/")
      continue()
    endif()
    set(_fixed "")
    foreach(_dir IN LISTS _dirs)
      if(_dir MATCHES "/opt/python/.*numpy")
        list(APPEND _fixed ${Python3_NumPy_INCLUDE_DIRS})
      elseif(_dir MATCHES "/opt/python/")
        list(APPEND _fixed ${Python3_INCLUDE_DIRS})
      else()
        list(APPEND _fixed ${_dir})
      endif()
    endforeach()
    list(REMOVE_DUPLICATES _fixed)
    set_target_properties(${_target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_fixed}")
  endforeach()
endfunction()

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Genome.msg"
  "msg/EpisodeSettings.msg"
  "msg/EvaluationRequest.msg"
  "msg/GenomeEvaluation.msg"
  "msg/EvaluationResult.msg"
  "msg/WorkerStatus.msg"
  "msg/PopulationStats.msg"
  DEPENDENCIES std_msgs
)

# After rosidl_generate_interfaces: it is what finds (imports) the Python-related targets.
eneat_remap_wheel_include_dirs()

ament_export_dependencies(rosidl_default_runtime)
ament_package()
