# Tests live beside the module they test: tests/<module>/CMakeLists.txt.
set(HOVERLINK_FIXTURES_DIR "${CMAKE_CURRENT_SOURCE_DIR}/fixtures")
set(HOVERLINK_VECTORS_DIR "${CMAKE_CURRENT_SOURCE_DIR}/vectors")

foreach(dir IN ITEMS common protocol firmware_shim natnet estimation control link ground sim app paper bench)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt")
    add_subdirectory(${dir})
  endif()
endforeach()

# The fuzz build writes the list of its fuzzers (name, binary, seed corpus) for scripts/test.
if(HOVERLINK_FUZZ)
  get_property(fuzzers GLOBAL PROPERTY HOVERLINK_FUZZERS)
  set(lines "")
  foreach(f IN LISTS fuzzers)
    get_property(corpus TARGET ${f} PROPERTY HOVERLINK_CORPUS)
    string(APPEND lines "${f}\t$<TARGET_FILE:${f}>\t${corpus}\n")
  endforeach()
  file(GENERATE OUTPUT "${PROJECT_BINARY_DIR}/fuzzers.tsv" CONTENT "${lines}")
  add_custom_target(fuzzers DEPENDS ${fuzzers})
endif()
