# Tests of protocol/ (SPEC.md, the C99 library and its C++ wrapper).
hoverlink_add_test(test_protocol_messages
  SOURCES test_messages.cpp
  LIBS hoverlink_protocol)
hoverlink_add_test(test_protocol_wire
  SOURCES test_wire.cpp
  LIBS hoverlink_protocol PkgConfig::SODIUM)
hoverlink_add_test(test_protocol_link
  SOURCES test_link.cpp
  LIBS hoverlink_protocol PkgConfig::SODIUM)
hoverlink_add_test(test_protocol_channel
  SOURCES test_channel.cpp
  LIBS hoverlink_protocol
  TIMEOUT 300)
hoverlink_add_test(test_protocol_vectors
  SOURCES test_vectors.cpp
  LIBS hoverlink_protocol PkgConfig::SODIUM nlohmann_json::nlohmann_json)

if(HOVERLINK_TESTS)
  # The worked examples of SPEC.md §9 are generated from the vectors and checked here.
  add_executable(gen_spec_examples gen_spec_examples.cpp)
  hoverlink_warnings(gen_spec_examples)
  target_link_libraries(gen_spec_examples PRIVATE hoverlink_protocol nlohmann_json::nlohmann_json)
  target_compile_definitions(gen_spec_examples PRIVATE HOVERLINK_VECTORS_DIR="${HOVERLINK_VECTORS_DIR}")
  add_test(NAME protocol.spec_examples
    COMMAND ${CMAKE_COMMAND} -DGEN=$<TARGET_FILE:gen_spec_examples>
      -DSPEC=${PROJECT_SOURCE_DIR}/protocol/SPEC.md -DVECTORS=${HOVERLINK_VECTORS_DIR}
      -P ${CMAKE_CURRENT_SOURCE_DIR}/check_spec_examples.cmake)
  set_tests_properties(protocol.spec_examples PROPERTIES LABELS unit)

  # hoverlink_protocol is freestanding C99: no heap, no stdio, no exit, no C++ runtime; only the
  # allowed headers.
  add_test(NAME protocol.freestanding
    COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DLIB=$<TARGET_FILE:hoverlink_protocol>
      -DSOURCES=${PROJECT_SOURCE_DIR}/protocol/src -DHEADERS=${PROJECT_SOURCE_DIR}/protocol/include/hoverlink
      -P ${CMAKE_CURRENT_SOURCE_DIR}/check_freestanding.cmake)
  set_tests_properties(protocol.freestanding PROPERTIES LABELS unit)
endif()

# Issue #2 asks for the link decoder to be fuzzed for at least 30 s on every run of scripts/test.
hoverlink_add_fuzzer(fuzz_protocol_decoder
  MIN_SECONDS 30
  SOURCES fuzz_protocol_decoder.cpp
  LIBS hoverlink_protocol
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/fuzz_protocol_decoder)

hoverlink_add_benchmark(protocol
  SOURCES bench_protocol.cpp
  LIBS hoverlink_protocol_cpp)
hoverlink_add_test(test_protocol_cpp
  SOURCES test_cpp_wrapper.cpp
  LIBS hoverlink_protocol_cpp)
