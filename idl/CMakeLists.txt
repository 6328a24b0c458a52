# ddc_types: every IDL type, generated at build time with fastddsgen 2.3.0 (-typeros2 for ROS 2 type
# names, -cs because ROS-style IDL has members named like their types, e.g. `Transition transition`).
# The generated code is not committed and is compiled without our warning flags.
find_program(DDC_FASTDDSGEN fastddsgen REQUIRED)
find_package(Python3 REQUIRED COMPONENTS Interpreter)

# Each entry: an IDL file relative to this directory. Its includes must come earlier in the list.
set(DDC_IDL_FILES
  builtin_interfaces/msg/Time.idl
  std_msgs/msg/Header.idl
  rosgraph_msgs/msg/Clock.idl
  lifecycle_msgs/msg/Lifecycle.idl
  rcl_interfaces/msg/Parameters.idl
  diagnostic_msgs/msg/Diagnostics.idl
  ddc_msgs/msg/Topics.idl
  ddc_srvs/srv/Services.idl
)

set(gen_root ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(all_idl_paths "")
foreach(idl IN LISTS DDC_IDL_FILES)
  list(APPEND all_idl_paths ${CMAKE_CURRENT_SOURCE_DIR}/${idl})
endforeach()

set(generated_sources "")
set(generated_headers "")
foreach(idl IN LISTS DDC_IDL_FILES)
  get_filename_component(rel_dir ${idl} DIRECTORY)
  get_filename_component(stem ${idl} NAME_WE)
  set(out_dir ${gen_root}/${rel_dir})
  set(outputs
    ${out_dir}/${stem}.h ${out_dir}/${stem}.cxx
    ${out_dir}/${stem}PubSubTypes.h ${out_dir}/${stem}PubSubTypes.cxx)
  # fastddsgen also regenerates every included IDL into out_dir; those copies are ignored (the
  # generated #include "pkg/msg/X.h" resolves against gen_root). It needs -d to exist already.
  # -t: fastddsgen preprocesses into <temp dir>/<Name>.idl.cc, by default /tmp/<Name>.idl.cc,
  # a name shared by every build on the host: two builds generating the same IDL at once read
  # each other's output (seen: Parameters.h including another checkout's Time.h by absolute
  # path). A temporary directory per IDL in this build directory keeps them apart.
  set(tmp_dir ${CMAKE_CURRENT_BINARY_DIR}/fastddsgen-tmp/${rel_dir}/${stem})
  add_custom_command(
    OUTPUT ${outputs}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${out_dir} ${tmp_dir}
    COMMAND ${DDC_FASTDDSGEN} -replace -cs -typeros2 -I ${CMAKE_CURRENT_SOURCE_DIR}
            -t ${tmp_dir} -d ${out_dir} ${CMAKE_CURRENT_SOURCE_DIR}/${idl} > ${out_dir}/${stem}.fastddsgen.log
    DEPENDS ${all_idl_paths}
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
    COMMENT "fastddsgen ${idl}"
    VERBATIM)
  list(APPEND generated_sources ${out_dir}/${stem}.cxx ${out_dir}/${stem}PubSubTypes.cxx)
  list(APPEND generated_headers ${out_dir}/${stem}.h ${out_dir}/${stem}PubSubTypes.h)
endforeach()

# Introspection (type registry + YAML printers for ddcctl topic echo), generated from the same IDL.
set(introspection_hpp ${gen_root}/ddc_types/introspection_generated.hpp)
set(introspection_cpp ${gen_root}/ddc_types/introspection_generated.cpp)
add_custom_command(
  OUTPUT ${introspection_hpp} ${introspection_cpp}
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/gen_introspection.py
          --out-dir ${gen_root}/ddc_types --idl-root ${CMAKE_CURRENT_SOURCE_DIR} ${DDC_IDL_FILES}
  DEPENDS ${all_idl_paths} ${CMAKE_CURRENT_SOURCE_DIR}/gen_introspection.py
  COMMENT "introspection for ddc_types"
  VERBATIM)

add_library(ddc_types STATIC
  ${generated_sources}
  ${introspection_cpp}
  src/yaml_writer.cpp)
# SYSTEM: the generated headers are not ours; keep them out of -Werror in every consumer.
target_include_directories(ddc_types SYSTEM PUBLIC ${gen_root})
target_include_directories(ddc_types PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ddc_types PUBLIC fastrtps fastcdr PRIVATE ddc_warnings)
set_source_files_properties(${generated_sources} ${introspection_cpp} PROPERTIES COMPILE_OPTIONS -w)
