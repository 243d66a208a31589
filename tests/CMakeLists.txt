# Tests live beside the module they test: tests/<module>/CMakeLists.txt.
set(HOVERLINK_FIXTURES_DIR "${CMAKE_CURRENT_SOURCE_DIR}/fixtures")
set(HOVERLINK_VECTORS_DIR "${CMAKE_CURRENT_SOURCE_DIR}/vectors")

foreach(dir IN ITEMS common protocol firmware_shim natnet estimation control link ground sim app paper bench)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt")
    add_subdirectory(${dir})
  endif()
endforeach()

# The sources are formatted with .clang-format (scripts/check-format; --fix to apply). Only in a
# git checkout (it checks the files git tracks) and where clang-format is installed.
find_program(HOVERLINK_CLANG_FORMAT clang-format)
find_program(HOVERLINK_GIT git)
if(HOVERLINK_TESTS AND HOVERLINK_CLANG_FORMAT AND HOVERLINK_GIT AND EXISTS "${PROJECT_SOURCE_DIR}/.git")
  add_test(NAME source_format COMMAND "${PROJECT_SOURCE_DIR}/scripts/check-format")
  set_tests_properties(source_format PROPERTIES LABELS unit TIMEOUT 120)
endif()

# The fuzz build writes the list of its fuzzers (name, binary, seed corpus, minimum seconds)
# for scripts/test.
if(HOVERLINK_FUZZ)
  get_property(fuzzers GLOBAL PROPERTY HOVERLINK_FUZZERS)
  set(lines "")
  foreach(f IN LISTS fuzzers)
    get_property(corpus TARGET ${f} PROPERTY HOVERLINK_CORPUS)
    get_property(min_seconds TARGET ${f} PROPERTY HOVERLINK_FUZZ_MIN_SECONDS)
    string(APPEND lines "${f}\t$<TARGET_FILE:${f}>\t${corpus}\t${min_seconds}\n")
  endforeach()
  file(GENERATE OUTPUT "${PROJECT_BINARY_DIR}/fuzzers.tsv" CONTENT "${lines}")
  add_custom_target(fuzzers DEPENDS ${fuzzers})
endif()
