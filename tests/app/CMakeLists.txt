hoverlink_add_test(test_operator_server SOURCES test_operator_server.cpp LIBS hoverlink_app
  LABELS integration)
hoverlink_add_test(test_app_config SOURCES test_app_config.cpp LIBS hoverlink_app)
# The shell in-process against the real shim behind a pty and the Motive emulator.
hoverlink_add_test(test_daemon_shell SOURCES test_daemon_shell.cpp
  LIBS hoverlink_app hoverlink_shim_host_hal LABELS integration)
# The executables: hoverlinkd's commands, signals and log, the hoverlink client.
hoverlink_add_test(test_hoverlinkd_cli SOURCES test_hoverlinkd_cli.cpp
  LIBS hoverlink_app hoverlink_shim_host_hal LABELS integration)
if(TARGET test_hoverlinkd_cli)
  target_compile_definitions(test_hoverlinkd_cli PRIVATE
    HOVERLINKD_PATH="$<TARGET_FILE:hoverlinkd>" HOVERLINK_PATH="$<TARGET_FILE:hoverlink>")
  add_dependencies(test_hoverlinkd_cli hoverlinkd hoverlink)
endif()
# Loopback flights against the simulator (real UDP, pty, shim) in real time: RUN_SERIAL (one at
# a time, no other test beside them: they are timing-sensitive). Label realtime (its only label:
# gtest_discover_tests takes one): scripts/test runs them in the sanitizer build apart from the
# rest, with the fuzzers at nice 19 beside them.
if(TARGET hoverlink-sim AND HOVERLINK_TESTS)
  hoverlink_add_test(test_loopback SOURCES test_loopback.cpp
    LIBS hoverlink_app hoverlink_shim_host_hal
    DEFINITIONS HOVERLINKD_PATH="$<TARGET_FILE:hoverlinkd>"
      HOVERLINK_SIM_PATH="$<TARGET_FILE:hoverlink-sim>"
    LABELS realtime TIMEOUT 120 RUN_SERIAL)
  add_dependencies(test_loopback hoverlinkd hoverlink-sim)
endif()

# Fuzz targets of the daemon's text inputs. fuzz_daemon_config: the whole configuration, files
# and includes in a private temporary directory beside the shipped vehicle.json and control.json.
hoverlink_add_fuzzer(fuzz_daemon_config SOURCES fuzz_daemon_config.cpp LIBS hoverlink_app
  CORPUS "${CMAKE_CURRENT_SOURCE_DIR}/corpus/fuzz_daemon_config")
target_compile_definitions(fuzz_daemon_config PRIVATE HOVERLINK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# fuzz_operator_request: the operator socket's request line -> reply line, the simulator's ready
# line, and the client's reading of replies and status (a selector byte picks one).
hoverlink_add_fuzzer(fuzz_operator_request SOURCES fuzz_operator_request.cpp LIBS hoverlink_app
  CORPUS "${CMAKE_CURRENT_SOURCE_DIR}/corpus/fuzz_operator_request")
