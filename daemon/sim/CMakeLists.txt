# Vehicle simulator, pure core: plant (6-DOF rigid body, rotors, drag, ground contact), wind and
# Dryden turbulence, IMU / mocap / radio sensor models, serial + XBee link model, "sim" config.
# No sockets, threads or clocks: everything steps on a virtual time given as argument.
add_library(hoverlink_sim STATIC
  config.cpp
  link_model.cpp
  plant.cpp
  sensors.cpp
  wind.cpp
  world.cpp)
hoverlink_warnings(hoverlink_sim)
target_include_directories(hoverlink_sim PUBLIC
  "${PROJECT_SOURCE_DIR}/daemon"
  # shim/airframe.h (motor geometry) and hoverlink/conventions.h: header-only C99, shared.
  "${PROJECT_SOURCE_DIR}/firmware_shim/include"
  "${PROJECT_SOURCE_DIR}/protocol/include")
# estimation: the angle convention (estimation/conventions.hpp) for the IMU model.
target_link_libraries(hoverlink_sim PUBLIC hoverlink_common hoverlink_estimation Eigen3::Eigen)

# Batch mode (still pure: virtual clock, no sockets): the simulated vehicle with the real
# firmware shim on its host HAL, the NatNet encode/parse path, scenarios, and the runner that
# drives the ground station's own core (hoverlink_ground) and link logic.
add_library(hoverlink_sim_batch STATIC
  batch.cpp
  mocap_bridge.cpp
  scenario.cpp
  vehicle_sim.cpp)
hoverlink_warnings(hoverlink_sim_batch)
target_compile_definitions(hoverlink_sim_batch PRIVATE HOVERLINK_VERSION="${PROJECT_VERSION}")
target_link_libraries(hoverlink_sim_batch PUBLIC hoverlink_sim hoverlink_ground hoverlink_natnet
  hoverlink_shim_host_hal fmt::fmt nlohmann_json::nlohmann_json)

# Loopback mode (Boost.Asio): the simulated vehicle in real time behind the NatNet emulator and
# a pseudo-terminal paced by the link model.
add_library(hoverlink_sim_loopback STATIC loopback.cpp pty.cpp)
hoverlink_warnings(hoverlink_sim_loopback)
target_link_libraries(hoverlink_sim_loopback PUBLIC hoverlink_sim_batch hoverlink_natnet_client
  hoverlink_link_core Boost::headers Threads::Threads)

# hoverlink-sim batch SCENARIO ... | hoverlink-sim loopback ...
add_executable(hoverlink-sim tools/sim_main.cpp)
hoverlink_warnings(hoverlink-sim)
target_compile_definitions(hoverlink-sim PRIVATE HOVERLINK_VERSION="${PROJECT_VERSION}"
  HOVERLINK_DEFAULT_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
target_link_libraries(hoverlink-sim PRIVATE hoverlink_sim_loopback CLI11::CLI11 spdlog::spdlog)
install(TARGETS hoverlink-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
