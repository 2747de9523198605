# training/: intman-train, the learning program (paper §IV, docs/design.md §8).
#   intman_replay   replay buffers (no libtorch: the fuzzer and the tests read them)
#   intman_environment  the environment (collector; no libtorch: the Python module steps it)
#   intman_training MAJA-DDPG and the CML procedure (libtorch)
#   intman-train    collect | merge | learn | evaluate | cml
# Only this folder links libtorch; intman runs the policy files with Eigen.
find_package(ZLIB REQUIRED)
add_library(intman_replay STATIC src/replay_buffer.cpp src/training_files.cpp)
target_include_directories(intman_replay PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(intman_replay PUBLIC intman_controller PRIVATE ZLIB::ZLIB
  nlohmann_json::nlohmann_json)
target_compile_options(intman_replay PRIVATE ${INTMAN_WARNINGS})
# The environment of §IV.A (collector: streams, the joint state, the rewards),
# without libtorch: intman-train collects with it, and the Python module's
# CrossingOrderEnv (python/src/env.cpp) steps it.
add_library(intman_environment STATIC src/collector.cpp)
target_include_directories(intman_environment PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(intman_environment PUBLIC intman_replay intman_app)
target_compile_options(intman_environment PRIVATE ${INTMAN_WARNINGS})
if(INTMAN_BUILD_PYTHON)  # linked into the module, a shared object
  set_target_properties(intman_replay intman_environment PROPERTIES POSITION_INDEPENDENT_CODE ON)
endif()

if(NOT INTMAN_BUILD_TRAINING)
  return()
endif()
find_package(Torch REQUIRED)
# libtorch multiplies its matrices through libblas.so.3. Debian's reference
# BLAS makes a learning iteration 12 times slower than OpenBLAS (48 ms against
# 4 ms here), but the rest of IntMan (Ipopt's solver figures) was measured
# with the reference BLAS, and scripts/install-deps.sh keeps it the system's.
# So intman-train alone finds the serial OpenBLAS first, through an RPATH that
# also holds for libtorch's own dependencies (DT_RPATH, not DT_RUNPATH).
function(intman_use_openblas target)
  set(dir /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/openblas-serial)
  if(EXISTS ${dir}/libblas.so.3)
    set_target_properties(${target} PROPERTIES BUILD_RPATH ${dir} INSTALL_RPATH ${dir})
    target_link_options(${target} PRIVATE -Wl,--disable-new-dtags)
  else()
    message(WARNING "no ${dir}/libblas.so.3 (libopenblas0-serial): "
      "${target} will learn about 12 times slower")
  endif()
endfunction()
# cml over the ranks of mpirun: Open MPI, as intman compare (the top level finds it).
add_library(intman_training STATIC src/maja_ddpg.cpp src/cml_procedure.cpp src/train_ranks.cpp
  src/finetune.cpp)
target_include_directories(intman_training PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_include_directories(intman_training SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})
target_link_libraries(intman_training PUBLIC intman_environment PRIVATE ${TORCH_LIBRARIES}
  MPI::MPI_CXX intman_compare)
target_compile_definitions(intman_training PRIVATE INTMAN_TRAIN_VERSION="${PROJECT_VERSION}")
set_source_files_properties(src/cml_procedure.cpp src/train_ranks.cpp src/finetune.cpp PROPERTIES
  COMPILE_OPTIONS "${INTMAN_WARNINGS}")

add_executable(intman-train src/train_main.cpp)
# libmpi first: Ipopt's MUMPS (libdmumps_seq) defines a do-nothing MPI_Init of
# its own, which would be bound instead when it comes first.
target_link_libraries(intman-train PRIVATE MPI::MPI_CXX intman_training CLI11::CLI11)
target_compile_options(intman-train PRIVATE ${INTMAN_WARNINGS})
add_dependencies(intman-train intman_networks)
intman_use_openblas(intman-train)
install(TARGETS intman-train RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
