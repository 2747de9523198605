# Builds every network in this folder from its plain-XML sources with netconvert.
# A network is a folder <name>/ holding <name>.netccfg (netconvert options and
# input files, relative to the folder) and the files it names; it becomes
# ${CMAKE_CURRENT_BINARY_DIR}/<name>.net.xml, built by the target intman_networks.
add_custom_target(intman_networks ALL)

# netconvert warns without SUMO_HOME (and falls back to built-in type maps);
# Debian's sumo package keeps its data under /usr/share/sumo.
set(INTMAN_NETCONVERT_ENV)
if(NOT DEFINED ENV{SUMO_HOME} AND EXISTS /usr/share/sumo/data)
  set(INTMAN_NETCONVERT_ENV ${CMAKE_COMMAND} -E env SUMO_HOME=/usr/share/sumo)
endif()

function(intman_add_network name)
  set(src_dir ${CMAKE_CURRENT_SOURCE_DIR}/${name})
  set(config ${src_dir}/${name}.netccfg)
  if(NOT EXISTS ${config})
    message(FATAL_ERROR "network ${name}: missing ${config}")
  endif()
  # Every file of the folder, so that an edit to any source rebuilds the network.
  file(GLOB sources CONFIGURE_DEPENDS ${src_dir}/*.xml ${src_dir}/*.netccfg)
  set(output ${CMAKE_CURRENT_BINARY_DIR}/${name}.net.xml)
  add_custom_command(
    OUTPUT ${output}
    COMMAND ${INTMAN_NETCONVERT_ENV} ${NETCONVERT} --configuration-file ${config} --output-file ${output}
    DEPENDS ${sources}
    WORKING_DIRECTORY ${src_dir}
    COMMENT "netconvert: ${name}.net.xml"
    VERBATIM)
  add_custom_target(intman_network_${name} DEPENDS ${output})
  add_dependencies(intman_networks intman_network_${name})
  set_property(GLOBAL APPEND PROPERTY INTMAN_NETWORKS ${output})
endfunction()

# The paper's warehouse intersection (docs/design.md §2.4) and its lab layout (Fig. 15).
intman_add_network(warehouse)
intman_add_network(lab)
# The warehouse with 40 m approaches: long queues, for the |V_p| scaling benchmark.
intman_add_network(warehouse_long)

# Warehouse grids of the paper's junction (docs/design.md §18.1), made by
# `intman network grid` (netgenerate lays them out) at build time, not
# committed: ${CMAKE_CURRENT_BINARY_DIR}/<name>/<name>.net.xml and its plain
# sources, built by the target intman_grid_networks (after intman itself).
add_custom_target(intman_grid_networks ALL)
function(intman_add_grid_network name)
  set(output_dir ${CMAKE_CURRENT_BINARY_DIR}/${name})
  set(output ${output_dir}/${name}.net.xml)
  add_custom_command(
    OUTPUT ${output}
    COMMAND ${INTMAN_NETCONVERT_ENV} $<TARGET_FILE:intman> network grid ${ARGN} --out ${output_dir} --quiet
    DEPENDS intman
    COMMENT "intman network grid: ${name}"
    VERBATIM)
  add_custom_target(intman_grid_network_${name} DEPENDS ${output})
  add_dependencies(intman_grid_networks intman_grid_network_${name})
endfunction()

# The 3 x 3 warehouse grid: links of 14 m (the paper's 7 m exit and 7 m
# approach end to end), boundary roads of 7 m.
intman_add_grid_network(grid3x3 --columns 3 --rows 3 --link-length 14 --boundary-length 7)
