# OPTIMIZED: the test itself runs long Riccati iterations and closed-loop simulations.
hoverlink_add_test(test_dare SOURCES test_dare.cpp LIBS hoverlink_control OPTIMIZED)
hoverlink_add_test(test_control_design SOURCES test_design.cpp LIBS hoverlink_control)
hoverlink_add_test(test_closed_loop SOURCES test_closed_loop.cpp LIBS hoverlink_control TIMEOUT 300
  OPTIMIZED)
hoverlink_add_test(test_reference SOURCES test_reference.cpp LIBS hoverlink_control)
hoverlink_add_test(test_control_config SOURCES test_control_config.cpp LIBS hoverlink_control)
hoverlink_add_test(test_gains_report SOURCES test_gains_report.cpp LIBS hoverlink_control)
hoverlink_add_test(test_estimator_in_loop SOURCES test_estimator_in_loop.cpp LIBS hoverlink_control
  OPTIMIZED
  TIMEOUT 300)
if(TARGET test_gains_report)
  add_dependencies(test_gains_report hoverlink-gains)  # the test runs the program too
endif()
# DARE per subsystem, the whole design, the controller's step (scripts/bench).
hoverlink_add_benchmark(control SOURCES bench_control.cpp LIBS hoverlink_control)
if(TARGET bench_control)
  target_compile_definitions(bench_control PRIVATE HOVERLINK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
