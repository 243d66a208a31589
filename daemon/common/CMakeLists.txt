# Small pieces every daemon module shares (config validation, the flight log).
add_library(hoverlink_common STATIC config_reader.cpp flight_log.cpp system.cpp vehicle_params.cpp)
hoverlink_warnings(hoverlink_common)
target_include_directories(hoverlink_common PUBLIC "${PROJECT_SOURCE_DIR}/daemon")
target_link_libraries(hoverlink_common PUBLIC nlohmann_json::nlohmann_json fmt::fmt)
