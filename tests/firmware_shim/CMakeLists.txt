# Tests of the onboard shim, run through the host HAL on a virtual clock, with frames built by
# the real protocol library.
set(shim_test_libs hoverlink_shim_host_hal hoverlink_shim hoverlink_protocol)

hoverlink_add_test(test_shim_mixer SOURCES test_mixer.cpp LIBS ${shim_test_libs})
hoverlink_add_test(test_shim_control SOURCES test_control.cpp LIBS ${shim_test_libs} Eigen3::Eigen)
hoverlink_add_test(test_shim_params SOURCES test_params.cpp LIBS ${shim_test_libs})
hoverlink_add_test(test_shim_states SOURCES test_state_machine.cpp LIBS ${shim_test_libs})
hoverlink_add_test(test_shim_flight SOURCES test_flight.cpp LIBS ${shim_test_libs})
hoverlink_add_test(test_shim_link SOURCES test_link.cpp LIBS ${shim_test_libs})
hoverlink_add_test(test_shim_ram SOURCES test_ram.cpp LIBS ${shim_test_libs})

# ---- build checks: the shim as it would be built for the Rabbit ------------------------------
find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(shim_check ${CMAKE_CURRENT_SOURCE_DIR}/check_c99_shim.py)
# What its objects need from outside: no heap, no C++ runtime or exceptions, no stdio; and no
# writable static data (all state is in hl_shim).
add_test(NAME shim_symbols
  COMMAND Python3::Interpreter ${shim_check} symbols ${CMAKE_NM} $<TARGET_FILE:hoverlink_shim>)
# Which headers its code includes, transitively: <stdint.h> <stddef.h> <string.h> <math.h> and
# the project's own C99 headers only.
add_test(NAME shim_headers COMMAND Python3::Interpreter ${shim_check} headers ${PROJECT_SOURCE_DIR})
set_tests_properties(shim_symbols shim_headers PROPERTIES LABELS unit)

# Stack: the shim and the protocol code it calls, compiled again at -O2 without sanitizers and
# with GCC's call-graph output; the checker walks the graph from the loop's entry points, fails
# on recursion, indirect calls or dynamic frames, and reports the worst-case depth.
if(CMAKE_C_COMPILER_ID STREQUAL "GNU" AND NOT HOVERLINK_FUZZ)
  get_target_property(protocol_sources hoverlink_protocol SOURCES)
  get_target_property(protocol_dir hoverlink_protocol SOURCE_DIR)
  set(protocol_c "")
  foreach(s IN LISTS protocol_sources)
    if(s MATCHES "\\.c$")
      if(IS_ABSOLUTE "${s}")
        list(APPEND protocol_c "${s}")
      else()
        list(APPEND protocol_c "${protocol_dir}/${s}")
      endif()
    endif()
  endforeach()
  set(shim_c "")
  foreach(s IN LISTS HOVERLINK_SHIM_SOURCES)
    list(APPEND shim_c "${PROJECT_SOURCE_DIR}/firmware_shim/${s}")
  endforeach()
  add_library(shim_callgraph OBJECT ${shim_c} ${protocol_c})
  target_include_directories(shim_callgraph PRIVATE
    ${PROJECT_SOURCE_DIR}/firmware_shim/include ${PROJECT_SOURCE_DIR}/protocol/include)
  target_compile_options(shim_callgraph PRIVATE -O2 -fno-sanitize=all -fcallgraph-info=su)
  set_target_properties(shim_callgraph PROPERTIES C_STANDARD 99 C_EXTENSIONS OFF)
  add_dependencies(test_shim_ram shim_callgraph)
  add_test(NAME shim_stack
    COMMAND Python3::Interpreter ${shim_check} stack
      ${CMAKE_CURRENT_BINARY_DIR}/CMakeFiles/shim_callgraph.dir
      hl_shim_poll hl_shim_start --limit 1024
      --report ${CMAKE_CURRENT_BINARY_DIR}/shim_stack_report.txt)
  set_tests_properties(shim_stack PROPERTIES LABELS unit)
endif()

# The vehicle's half of the link decoder (the shim's frame handling), as long as the ground's.
hoverlink_add_fuzzer(fuzz_shim
  MIN_SECONDS 30
  SOURCES fuzz_shim.cpp
  LIBS ${shim_test_libs}
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/fuzz_shim)
