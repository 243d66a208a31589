# Smoke test of the paper reproduction's analysis (scripts/paper): the energy and tracking
# metrics on synthetic data and a tiny synthetic flight log, each with a known answer.
# Debian's python3 with python3-numpy (scripts/setup); no compiled code.
if(NOT HOVERLINK_TESTS)
  return()  # e.g. the fuzz preset: fuzzers only
endif()
find_program(HOVERLINK_SYSTEM_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT HOVERLINK_SYSTEM_PYTHON3)
  message(STATUS "tests/paper: /usr/bin/python3 not found, paper_metrics skipped")
  return()
endif()
add_test(NAME paper_metrics
         COMMAND ${HOVERLINK_SYSTEM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_paper_metrics.py)
set_tests_properties(paper_metrics PROPERTIES
  LABELS unit
  TIMEOUT 60
  ENVIRONMENT "HOVERLINK_SOURCE_DIR=${PROJECT_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1;MPLBACKEND=Agg")
