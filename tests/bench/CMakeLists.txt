# Benchmark programs that are not Google Benchmark cases (scripts/bench runs every bench_*;
# these it runs through scripts/bench-latency and scripts/bench-link-budget). They measure real
# time and real sockets and ptys; nothing here is a test. docs/BENCHMARKS.md.
if(NOT HOVERLINK_BENCH OR HOVERLINK_FUZZ)
  return()
endif()

# A whole flight in one process: the daemon on its own thread, the real shim behind a pty, the
# Motive emulator's handshake, a timed NatNet stream, and the floor forwarder.
add_library(hoverlink_bench_rig STATIC
  flight_rig.cpp
  floor_forwarder.cpp
  mocap_sender.cpp
  pty_far_end.cpp
  shim_vehicle.cpp)
hoverlink_warnings(hoverlink_bench_rig)
target_include_directories(hoverlink_bench_rig PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(hoverlink_bench_rig PUBLIC hoverlink_app hoverlink_shim_host_hal
  Threads::Threads)
target_compile_definitions(hoverlink_bench_rig PRIVATE HOVERLINK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(hoverlink-bench-latency latency_main.cpp)
hoverlink_warnings(hoverlink-bench-latency)
target_link_libraries(hoverlink-bench-latency PRIVATE hoverlink_bench_rig CLI11::CLI11)

add_executable(hoverlink-bench-link-budget link_budget_main.cpp)
hoverlink_warnings(hoverlink-bench-link-budget)
target_link_libraries(hoverlink-bench-link-budget PRIVATE hoverlink_bench_rig CLI11::CLI11)
target_compile_definitions(hoverlink-bench-link-budget PRIVATE
  HOVERLINK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
