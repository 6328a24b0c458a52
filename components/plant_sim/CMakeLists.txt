# components/plant_sim: the plant (components/plant) behind the real interfaces (DESIGN §1, §6).
#   plant_sim_core — no DDS: the real-time pacer, the COMS frame builder, the muscle-command
#                    matcher and the send-side CAN transports.
#   plant_sim_node — the lifecycle node (links the runtime); tests run it in-process.
#   plant_sim      — the executable.

add_library(plant_sim_core
  src/coms_frame_builder.cpp
  src/muscle_command.cpp
  src/send_transport.cpp
  src/sim_pacer.cpp
)
add_library(ddc::plant_sim ALIAS plant_sim_core)
target_include_directories(plant_sim_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(plant_sim_core PUBLIC cxx_std_20)
target_link_libraries(plant_sim_core PUBLIC plant_core can_core PRIVATE ddc_warnings)

add_library(plant_sim_node
  src/plant_sim_node.cpp
)
target_link_libraries(plant_sim_node PUBLIC plant_sim_core ddc_runtime PRIVATE ddc_warnings)

add_executable(plant_sim src/main.cpp)
target_link_libraries(plant_sim PRIVATE plant_sim_node ddc_warnings)
