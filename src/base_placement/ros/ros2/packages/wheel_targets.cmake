# The ROS 2 Jazzy wheels on PyPI export their `<pkg>__rosidl_generator_py` targets with include
# directories of the machine that built the wheels (/opt/python/cp311-cp311/include/python3.11 and
# NumPy 2's numpy/_core/include there), which do not exist here; CMake refuses to generate a build
# that uses such a target. base_placement_point_wheel_targets_here() points every missing include
# directory of an imported target at this machine's own: the Python headers of the interpreter the
# build uses and NumPy's include directory. Any other missing directory is an error.

function(base_placement_point_wheel_targets_here)
  find_package(Python3 REQUIRED COMPONENTS Interpreter Development)
  execute_process(
    COMMAND "${Python3_EXECUTABLE}" -c "import numpy; print(numpy.get_include())"
    OUTPUT_VARIABLE numpy_include OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE numpy_status)
  if(NOT numpy_status EQUAL 0)
    message(FATAL_ERROR "NumPy is not importable by ${Python3_EXECUTABLE}")
  endif()
  get_property(targets DIRECTORY PROPERTY IMPORTED_TARGETS)
  foreach(target IN LISTS targets)
    get_target_property(dirs ${target} INTERFACE_INCLUDE_DIRECTORIES)
    if(NOT dirs)
      continue()
    endif()
    set(fixed "")
    set(changed FALSE)
    foreach(dir IN LISTS dirs)
      if(dir MATCHES "^\\$<" OR EXISTS "${dir}")
        list(APPEND fixed "${dir}")
      elseif(dir MATCHES "/include/python3\\.[0-9]+$")
        list(APPEND fixed ${Python3_INCLUDE_DIRS})
        set(changed TRUE)
      elseif(dir MATCHES "/numpy/(_)?core/include$")
        list(APPEND fixed "${numpy_include}")
        set(changed TRUE)
      else()
        message(FATAL_ERROR "${target} names the include directory ${dir}, which does not exist")
      endif()
    endforeach()
    if(changed)
      list(REMOVE_DUPLICATES fixed)
      set_target_properties(${target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${fixed}")
      message(STATUS "${target}: include directories of the wheel build replaced by this machine's")
    endif()
  endforeach()
endfunction()
