# The daemon's units without DDS (the vehicle node and its loop, pacing, arbiter, state writer
# thread) are a library of its own, so that the unit tests link them without the daemon. The
# node, the command intake and the external control reach the transport through VehiclePort
# (vehicle_port.hpp): they are tested with an in-memory port; suspd's is DDS
# (dds_vehicle_node.cpp).
add_library(suspd_core STATIC vehicle_node.cpp pacing.cpp arbiter.cpp state_publisher.cpp
                              stall_watch.cpp command_intake.cpp external_control.cpp
                              rejection_log.cpp realtime_priority.cpp)
target_include_directories(suspd_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(suspd_core PUBLIC suspftc_service suspftc_io suspftc_util Threads::Threads
                                 PRIVATE spdlog::spdlog suspftc_warnings)
# Campaigns, their merge and plot, and the run summary: what suspd and the offline program share.
add_library(suspftc_offline STATIC offline.cpp)
target_include_directories(suspftc_offline PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(suspftc_offline PUBLIC suspftc_common spdlog::spdlog Threads::Threads
                                      PRIVATE suspftc_warnings)
add_executable(suspd suspd_main.cpp suspd_options.cpp suspd_fleet.cpp suspd_log.cpp
                     dds_vehicle_node.cpp dds_vehicle_port.cpp)
target_link_libraries(suspd PRIVATE suspd_core suspftc_offline suspftc_dds suspftc_common suspftc_cli CLI11::CLI11 spdlog::spdlog Threads::Threads
                            suspftc_warnings)
# The offline program: runs, campaigns, merges and reports without DDS (it links no DDS).
add_executable(suspsim suspsim_main.cpp)
target_link_libraries(suspsim PRIVATE suspftc_offline suspftc_common suspftc_cli CLI11::CLI11
                              spdlog::spdlog Threads::Threads suspftc_warnings)
# After a campaign, suspd and suspsim draw criticality.png with campaign_plot.py, found next to
# the program (this copy in the build tree) or in the install's share/suspftc/.
configure_file(${PROJECT_SOURCE_DIR}/scripts/campaign_plot.py
               ${CMAKE_CURRENT_BINARY_DIR}/campaign_plot.py COPYONLY)
install(TARGETS suspd suspsim RUNTIME DESTINATION bin)
install(FILES ${PROJECT_SOURCE_DIR}/scripts/campaign_plot.py DESTINATION share/suspftc)
