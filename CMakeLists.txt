cmake_minimum_required(VERSION 3.25)
project(IntMan VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(INTMAN_BUILD_TESTS "Build the GoogleTest suites" ON)
option(INTMAN_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(INTMAN_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
# The Python module (python/): not under the sanitizers, since an ASan'd
# extension cannot load into an interpreter that is not.
include(CMakeDependentOption)
cmake_dependent_option(INTMAN_BUILD_PYTHON "Build the Python module intman (pybind11)" ON
  "NOT INTMAN_SANITIZE" OFF)

if(INTMAN_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
# CBC (with Clp and Cgl): the certified bound on combined optimization.
pkg_check_modules(CBC REQUIRED IMPORTED_TARGET cbc)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(fmt REQUIRED)
find_package(pugixml REQUIRED)
find_program(NETCONVERT netconvert REQUIRED)
find_program(NETGENERATE netgenerate REQUIRED)  # intman network grid lays grids out with it
# SUMO's C++ clients: libsumo (in-process) and libtraci (TraCI), Debian's sumo package.
find_package(SUMO CONFIG REQUIRED PATHS /usr/share/sumo/cmake)
find_program(SUMO_BINARY sumo REQUIRED)

set(INTMAN_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)

# --- networks: SUMO plain XML -> .net.xml, built with netconvert -------------
add_subdirectory(sumo_net)

# --- controller/: the library at the heart (Eigen, Ipopt, CBC; nlohmann's
#     header-only JSON reads learned policy files, nothing else) ---------------
file(GLOB INTMAN_CONTROLLER_SOURCES CONFIGURE_DEPENDS controller/src/*.cpp)
add_library(intman_controller ${INTMAN_CONTROLLER_SOURCES})
add_library(IntMan::controller ALIAS intman_controller)
target_include_directories(intman_controller PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/controller/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(intman_controller PUBLIC Eigen3::Eigen PRIVATE PkgConfig::IPOPT PkgConfig::CBC
  $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)
target_compile_options(intman_controller PRIVATE ${INTMAN_WARNINGS})
set_target_properties(intman_controller PROPERTIES OUTPUT_NAME intman_controller EXPORT_NAME controller
  POSITION_INDEPENDENT_CODE ON)

# --- src/: one library per folder, with no cycle between folders -----------
#   util      paths of data files, output directories, input errors
#   network   SUMO .net.xml -> Geometry, footprint clearances, geometry.json
#   scenario  scenario TOML files
#   demand    robot streams: Poisson draws and SUMO route files
#   instances problems (10)/(12) as JSON, solver comparison
#   world     the contract between the run loop and a world (Backend)
#   run       the run loop, its observers and outputs, the prepared run, the
#             run configuration and the world registry (no concrete world)
#   kinematic the world of the exact double integrator
#   sumo      the SUMO world (libsumo, TraCI) and sumo-native
#   compare   intman compare: policies x scenarios x rates x streams, tables
#   render    run directories -> videos and space-time pictures (OpenCV)
#   mocap     motion capture: the NatNet decoder, packet captures (libpcap)
#   lab       the lab world: robots over their links, the mocap, sessions
#   fleet     the fleet emulator: lab robots, their links, the mocap
#   app       the composition root: the built-in worlds registered
#   cli       the intman program
function(intman_folder_library name folder)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/${folder}/*.cpp)
  add_library(${name} STATIC ${sources})
  target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_compile_options(${name} PRIVATE ${INTMAN_WARNINGS})
  # The Python module is a shared object that links these archives.
  if(INTMAN_BUILD_PYTHON)
    set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  endif()
endfunction()
intman_folder_library(intman_util util)
target_link_libraries(intman_util PUBLIC nlohmann_json::nlohmann_json fmt::fmt)
target_compile_definitions(intman_util PUBLIC
  INTMAN_BUILD_NET_DIR="${CMAKE_CURRENT_BINARY_DIR}/sumo_net"
  INTMAN_SOURCE_SCENARIO_DIR="${CMAKE_CURRENT_SOURCE_DIR}/scenarios"
  INTMAN_INSTALL_DATA_DIR="${CMAKE_INSTALL_FULL_DATADIR}/intman")
intman_folder_library(intman_network network)
target_link_libraries(intman_network PUBLIC intman_controller intman_util PRIVATE pugixml::pugixml)
intman_folder_library(intman_scenario scenario)
target_link_libraries(intman_scenario PUBLIC intman_controller intman_util
  PRIVATE tomlplusplus::tomlplusplus)
intman_folder_library(intman_demand demand)
target_link_libraries(intman_demand PUBLIC intman_scenario intman_network PRIVATE pugixml::pugixml)
intman_folder_library(intman_instances instances)
target_link_libraries(intman_instances PUBLIC intman_controller intman_util)
intman_folder_library(intman_world world)
target_link_libraries(intman_world PUBLIC intman_network intman_util)
intman_folder_library(intman_run run)
target_link_libraries(intman_run PUBLIC intman_world intman_demand intman_instances)
intman_folder_library(intman_kinematic kinematic)
target_link_libraries(intman_kinematic PUBLIC intman_run)
intman_folder_library(intman_sumo sumo)
target_link_libraries(intman_sumo PUBLIC intman_run PRIVATE SUMO::libsumocpp SUMO::libtracicpp)
# firmware/: the robot link's messages (shared with the PC) and the robot's
# control core, portable C++14; tests/firmware also cross-compiles them for
# the AVR.
add_library(intman_link STATIC firmware/link/link_protocol.cpp firmware/core/robot_core.cpp)
target_include_directories(intman_link PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/firmware/link
  ${CMAKE_CURRENT_SOURCE_DIR}/firmware/core)
target_compile_options(intman_link PRIVATE ${INTMAN_WARNINGS})
pkg_check_modules(PCAP REQUIRED IMPORTED_TARGET libpcap)
intman_folder_library(intman_mocap mocap)
target_link_libraries(intman_mocap PUBLIC intman_util intman_network PRIVATE PkgConfig::PCAP)
# The lab backend: the robots over their links, the mocap, the perimeter ring.
intman_folder_library(intman_lab lab)
find_package(ZLIB REQUIRED)  # recorded lab sessions are gzip
target_link_libraries(intman_lab PUBLIC intman_run intman_mocap intman_link
  PRIVATE tomlplusplus::tomlplusplus ZLIB::ZLIB)
# The fleet emulator: lab robots (the firmware core) behind emulated links,
# and an emulated motion capture publishing NatNet; in lock step, the lab
# backend's transport.
intman_folder_library(intman_fleet fleet)
target_link_libraries(intman_fleet PUBLIC intman_network intman_mocap intman_link intman_lab)
# The composition root: every built-in world, registered (app/builtin_worlds.hpp).
intman_folder_library(intman_app app)
target_link_libraries(intman_app PUBLIC intman_sumo intman_kinematic intman_lab intman_fleet)
# intman compare: many streams on worker processes, resumable tables; the
# ranks of mpirun (Open MPI) as shards.
set(MPI_CXX_SKIP_MPICXX TRUE)  # MPI's C interface only, not the removed C++ bindings
find_package(MPI REQUIRED COMPONENTS CXX)
intman_folder_library(intman_compare compare)
target_link_libraries(intman_compare PUBLIC intman_run intman_safety_checker PRIVATE MPI::MPI_CXX)
# The renderer reads run directories only: no backend, no controller run.
# It encodes with FFmpeg's libraries itself (render/video_encoder.hpp says
# why); OpenCV's videoio only decodes, in the tests.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio)
pkg_check_modules(LIBAV REQUIRED IMPORTED_TARGET libavcodec libavformat libavutil libswscale)
find_package(Threads REQUIRED)  # libfccp reads ahead on a thread; so does the encoder
intman_folder_library(intman_render render)
target_link_libraries(intman_render PUBLIC intman_network intman_util ${OpenCV_LIBS}
  PRIVATE PkgConfig::LIBAV Threads::Threads)
target_include_directories(intman_render SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})

add_executable(intman src/cli/main.cpp src/cli/scenario_command.cpp src/cli/render_command.cpp
  src/cli/compare_command.cpp src/cli/optgap_command.cpp src/cli/mocap_command.cpp
  src/cli/capacity_command.cpp src/cli/network_command.cpp)
target_include_directories(intman PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(intman PRIVATE intman_app intman_compare intman_render intman_mocap CLI11::CLI11)
target_compile_options(intman PRIVATE ${INTMAN_WARNINGS})
add_dependencies(intman intman_networks)

# --- tools/: the independent safety checker (shares no controller code) -----
add_subdirectory(tools/safety_checker)
if(INTMAN_BUILD_PYTHON)  # linked into the Python module too (intman_folder_library says why)
  set_target_properties(intman_link intman_safety_checker PROPERTIES POSITION_INDEPENDENT_CODE ON)
endif()
# intman-fleet: the fleet emulator in real time, a process of its own.
add_executable(intman-fleet tools/fleet/intman_fleet.cpp)
target_link_libraries(intman-fleet PRIVATE intman_fleet CLI11::CLI11)
target_compile_options(intman-fleet PRIVATE ${INTMAN_WARNINGS})
add_dependencies(intman-fleet intman_networks)

# --- training/: intman-train, the only program that links libtorch ----------
option(INTMAN_BUILD_TRAINING "Build intman-train (needs libtorch)" ON)
add_subdirectory(training)

if(INTMAN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(INTMAN_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
# --- python/: the module intman (pybind11), build/python/intman -------------
if(INTMAN_BUILD_PYTHON)
  add_subdirectory(python)
endif()

# --- install + CMake package -------------------------------------------------
install(TARGETS intman_controller EXPORT IntManTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY controller/include/intman DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS intman intman-check intman-fleet RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY scenarios/ DESTINATION ${CMAKE_INSTALL_DATADIR}/intman/scenarios)
install(DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/sumo_net/ DESTINATION ${CMAKE_INSTALL_DATADIR}/intman/networks
  FILES_MATCHING PATTERN "*.net.xml" PATTERN "CMakeFiles" EXCLUDE)
install(EXPORT IntManTargets NAMESPACE IntMan:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/IntMan)
configure_package_config_file(cmake/IntManConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/IntManConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/IntMan)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/IntManConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/IntManConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/IntManConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/IntMan)
