hoverlink_add_test(test_line_budget SOURCES test_line_budget.cpp LIBS hoverlink_link)
hoverlink_add_test(test_serial_port SOURCES test_serial_port.cpp LIBS hoverlink_link
  LABELS integration)
hoverlink_add_test(test_link_config SOURCES test_link_config.cpp LIBS hoverlink_link)
# The ground end's downlink handling and uplink accounting under arbitrary and forged frames.
hoverlink_add_fuzzer(fuzz_ground_link SOURCES fuzz_ground_link.cpp LIBS hoverlink_link_core
  CORPUS "${CMAKE_CURRENT_SOURCE_DIR}/corpus/fuzz_ground_link")
