include(GoogleTest)

# Optimisation for the test programs' own code, after the build type's flags (so it wins):
# CI builds them cheaper than the code under test, which keeps the build type's flags. Empty:
# the build type's flags. A test whose own code does heavy numerics says OPTIMIZED to keep them.
set(HOVERLINK_TEST_CXX_FLAGS "" CACHE STRING
  "Extra compile flags for test programs' own sources (e.g. -O1); the code under test is unaffected")

# hoverlink_add_test(<name> SOURCES ... LIBS ... [DEFINITIONS ...] [LABELS ...] [TIMEOUT s]
#                    [OPTIMIZED] [RUN_SERIAL])
# One GoogleTest executable; every TEST in it becomes its own ctest entry. RUN_SERIAL: its tests
# run one at a time with nothing beside them (real-time flights).
function(hoverlink_add_test name)
  cmake_parse_arguments(arg "OPTIMIZED;RUN_SERIAL" "TIMEOUT" "SOURCES;LIBS;LABELS;DEFINITIONS" ${ARGN})
  if(NOT HOVERLINK_TESTS)
    return() # e.g. the fuzz preset: fuzzers only
  endif()
  add_executable(${name} ${arg_SOURCES})
  hoverlink_warnings(${name})
  if(HOVERLINK_TEST_CXX_FLAGS AND NOT arg_OPTIMIZED)
    separate_arguments(test_flags UNIX_COMMAND "${HOVERLINK_TEST_CXX_FLAGS}")
    target_compile_options(${name} PRIVATE ${test_flags})
  endif()
  target_link_libraries(${name} PRIVATE ${arg_LIBS} GTest::gtest GTest::gmock GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    HOVERLINK_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    HOVERLINK_FIXTURES_DIR="${HOVERLINK_FIXTURES_DIR}"
    HOVERLINK_VECTORS_DIR="${HOVERLINK_VECTORS_DIR}"
    HOVERLINK_BINARY_DIR="${PROJECT_BINARY_DIR}"
    ${arg_DEFINITIONS})
  if(NOT arg_TIMEOUT)
    set(arg_TIMEOUT 120)
  endif()
  if(NOT arg_LABELS)
    set(arg_LABELS unit)
  endif()
  set(serial "")
  if(arg_RUN_SERIAL)
    set(serial RUN_SERIAL TRUE)
  endif()
  gtest_discover_tests(${name}
    DISCOVERY_MODE PRE_TEST
    DISCOVERY_TIMEOUT 60
    PROPERTIES TIMEOUT ${arg_TIMEOUT} LABELS "${arg_LABELS}" ${serial})
endfunction()

# hoverlink_add_fuzzer(<name> SOURCES ... LIBS ... [CORPUS dir] [MIN_SECONDS s])
# With HOVERLINK_FUZZ: a libFuzzer program that scripts/test runs for a bounded time
# (FUZZ_SECONDS, and at least MIN_SECONDS for targets that must get more).
# Without: the same LLVMFuzzerTestOneInput linked to a small driver that replays the seed
# corpus, registered as a ctest test, so every seed stays a regression test in every build.
set_property(GLOBAL PROPERTY HOVERLINK_FUZZERS "")
function(hoverlink_add_fuzzer name)
  cmake_parse_arguments(arg "" "CORPUS;MIN_SECONDS" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${arg_SOURCES})
  hoverlink_warnings(${name})
  target_link_libraries(${name} PRIVATE ${arg_LIBS})
  if(HOVERLINK_FUZZ)
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    set_property(GLOBAL APPEND PROPERTY HOVERLINK_FUZZERS ${name})
    if(NOT arg_MIN_SECONDS)
      set(arg_MIN_SECONDS 0)
    endif()
    set_property(TARGET ${name} PROPERTY HOVERLINK_FUZZ_MIN_SECONDS ${arg_MIN_SECONDS})
    if(arg_CORPUS)
      set_property(TARGET ${name} PROPERTY HOVERLINK_CORPUS "${arg_CORPUS}")
      if(HOVERLINK_TESTS)
        # libFuzzer runs every seed once at start-up; -runs=0 stops there.
        add_test(NAME ${name}.seed_corpus COMMAND ${name} -runs=0 "${arg_CORPUS}")
        set_tests_properties(${name}.seed_corpus PROPERTIES LABELS fuzz-replay TIMEOUT 120)
      endif()
    endif()
  else()
    target_sources(${name} PRIVATE "${PROJECT_SOURCE_DIR}/tests/fuzz/replay_main.cpp")
    if(arg_CORPUS)
      add_test(NAME ${name}.seed_corpus COMMAND ${name} "${arg_CORPUS}")
      set_tests_properties(${name}.seed_corpus PROPERTIES LABELS fuzz-replay TIMEOUT 120)
    endif()
  endif()
endfunction()

# hoverlink_add_benchmark(<name> SOURCES ... LIBS ...)
# A Google Benchmark program named bench_<name>; scripts/bench runs every one of them.
function(hoverlink_add_benchmark name)
  cmake_parse_arguments(arg "" "" "SOURCES;LIBS" ${ARGN})
  if(NOT HOVERLINK_BENCH OR HOVERLINK_FUZZ)
    return()
  endif()
  add_executable(bench_${name} ${arg_SOURCES})
  hoverlink_warnings(bench_${name})
  target_link_libraries(bench_${name} PRIVATE ${arg_LIBS} benchmark::benchmark benchmark::benchmark_main)
  set_property(GLOBAL APPEND PROPERTY HOVERLINK_BENCHMARKS bench_${name})
endfunction()
