# plant_core: ankle + pedal + COMS-on-roller physics and sensors (DESIGN §6). No DDS.
add_library(plant_core
  src/elements.cpp
  src/geometry.cpp
  src/params.cpp
  src/plant.cpp
)
target_include_directories(plant_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(plant_core PRIVATE yaml-cpp ddc_warnings)
