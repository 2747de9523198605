find_package(GTest REQUIRED)
include(GoogleTest)
# One test program per *_test.cpp file; support/ is a small shared library
# (fixtures, statistics, scratch directories and subprocesses) on the
# controller alone. Each folder's tests link the library they test and no more:
# the controller tests link neither SUMO nor the command line.
file(GLOB INTMAN_TEST_SUPPORT CONFIGURE_DEPENDS support/*.cpp)
add_library(intman_test_support STATIC ${INTMAN_TEST_SUPPORT})
target_include_directories(intman_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(intman_test_support PUBLIC intman_controller GTest::gtest)
target_compile_definitions(intman_test_support PUBLIC
  INTMAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  INTMAN_BINARY_DIR="${PROJECT_BINARY_DIR}"
  INTMAN_EXE="$<TARGET_FILE:intman>"
  INTMAN_CHECK_EXE="$<TARGET_FILE:intman-check>"
  INTMAN_FLEET_EXE="$<TARGET_FILE:intman-fleet>"
  INTMAN_NETCONVERT="${NETCONVERT}")
set(INTMAN_TESTS_LINK_controller intman_instances)
set(INTMAN_TESTS_LINK_network intman_network intman_scenario intman_safety_checker)
set(INTMAN_TESTS_LINK_scenario intman_demand)
set(INTMAN_TESTS_LINK_demand intman_demand)
set(INTMAN_TESTS_LINK_backends intman_app intman_safety_checker)
set(INTMAN_TESTS_LINK_checker intman_network intman_safety_checker)
set(INTMAN_TESTS_LINK_util intman_util)
set(INTMAN_TESTS_LINK_instances intman_instances)
set(INTMAN_TESTS_LINK_run intman_app intman_safety_checker)
set(INTMAN_TESTS_LINK_render intman_render)
set(INTMAN_TESTS_LINK_compare intman_compare intman_app)
set(INTMAN_TESTS_LINK_mocap intman_mocap PkgConfig::PCAP)
set(INTMAN_TESTS_LINK_firmware intman_link)
set(INTMAN_TESTS_LINK_fleet intman_fleet)
set(INTMAN_TESTS_LINK_lab intman_app intman_safety_checker ZLIB::ZLIB)
set(INTMAN_TESTS_LINK_training intman_training)
set(INTMAN_TESTS_LINK_replay_world intman_compare intman_app)
# The test programs' own code is compiled for compile time, not speed: what
# they test (the libraries and the programs they run) keeps the build's flags.
# -Og halves a test file's compile time against -O3; under the sanitizers, -O0
# (still instrumented) halves it against -O1 -g1. CI's two builds spend most of
# their time on the test files.
if(INTMAN_SANITIZE)
  set(INTMAN_TEST_COMPILE_OPTIONS -O0 -g0)
else()
  set(INTMAN_TEST_COMPILE_OPTIONS -Og)
endif()
# gtest's header and the standard library's, parsed once for every test
# program: intman_test_pch's precompiled header, built with no definitions of
# ours (GCC uses it only where no macro it was built with differs), reused by
# each. It saves about 0.8 s of a test file's compile.
add_library(intman_test_pch OBJECT pch.cpp)
target_link_libraries(intman_test_pch PRIVATE GTest::gtest)
target_compile_options(intman_test_pch PRIVATE ${INTMAN_TEST_COMPILE_OPTIONS})
target_precompile_headers(intman_test_pch PRIVATE <gtest/gtest.h> <filesystem> <functional> <map>
  <memory> <sstream> <string> <vector>)
file(GLOB_RECURSE INTMAN_TESTS CONFIGURE_DEPENDS *_test.cpp)
if(NOT TARGET intman_training)  # built without libtorch (INTMAN_BUILD_TRAINING=OFF)
  list(FILTER INTMAN_TESTS EXCLUDE REGEX "/training/")
endif()
foreach(test_src ${INTMAN_TESTS})
  get_filename_component(test_name ${test_src} NAME_WE)
  get_filename_component(test_dir ${test_src} DIRECTORY)
  get_filename_component(test_folder ${test_dir} NAME)
  if(NOT DEFINED INTMAN_TESTS_LINK_${test_folder})
    message(FATAL_ERROR "tests/${test_folder}: say what its tests link (INTMAN_TESTS_LINK_${test_folder})")
  endif()
  add_executable(${test_name} ${test_src})
  target_compile_options(${test_name} PRIVATE ${INTMAN_TEST_COMPILE_OPTIONS})
  target_precompile_headers(${test_name} REUSE_FROM intman_test_pch)
  target_link_libraries(${test_name} PRIVATE intman_test_support GTest::gtest_main PkgConfig::IPOPT
    ${INTMAN_TESTS_LINK_${test_folder}})
  add_dependencies(${test_name} intman intman-check intman-fleet intman_networks
    intman_grid_networks)
  gtest_discover_tests(${test_name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
  if(test_folder STREQUAL "training")
    intman_use_openblas(${test_name})  # training/CMakeLists.txt
    # They run intman-train itself (train_bad_input_test); the asan build has no training.
    target_compile_definitions(${test_name} PRIVATE INTMAN_TRAIN_EXE="$<TARGET_FILE:intman-train>")
    add_dependencies(${test_name} intman-train)
  endif()
endforeach()

# The robot link cross-compiled for the ATmega32U4 (gcc-avr), with its size.
add_test(NAME firmware.avr_build
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -DWORK_DIR=${PROJECT_BINARY_DIR}/firmware-avr
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/firmware/avr_build.cmake)
set_tests_properties(firmware.avr_build PROPERTIES TIMEOUT 120)

# find_package(IntMan) from an installed tree.
# A sanitized library needs a sanitized consumer.
set(INTMAN_CONSUMER_FLAGS "")
if(INTMAN_SANITIZE)
  set(INTMAN_CONSUMER_FLAGS "-fsanitize=address,undefined")
endif()
add_test(NAME package.find_package_consumer
         COMMAND ${CMAKE_COMMAND} -DBINARY_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                 "-DCONSUMER_FLAGS=${INTMAN_CONSUMER_FLAGS}"
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/package/package_test.cmake)
set_tests_properties(package.find_package_consumer PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)

# ipm against Ipopt on the saved instances (tests/data/README.md). The tuning
# set: every 40th in the suite, all of them (about 12,800 instances, 20 minutes
# on two cores: Ipopt needs most of the time) in an opt-in test, label
# "opt-in", which the presets leave out: ctest --test-dir build -L opt-in.
# The held-out sample: every 10th in the suite, all of it in the Long test.
foreach(test IN ITEMS "EveryFortiethSavedInstance solver_instances 40 default"
                      "AllSavedInstancesLong solver_instances 1 opt-in"
                      "EveryTenthHeldOutInstance heldout_sample 10 default"
                      "AllHeldOutSampleLong heldout_sample 1 default")
  string(REPLACE " " ";" test "${test}")
  list(GET test 0 name)
  list(GET test 1 set)
  list(GET test 2 every)
  list(GET test 3 label)
  add_test(NAME solver_agreement.${name}
           COMMAND ${CMAKE_COMMAND} -DINTMAN=$<TARGET_FILE:intman>
                   -DARCHIVE=${CMAKE_CURRENT_SOURCE_DIR}/data/${set}.tar.xz -DJSONL=${set}.jsonl
                   -DWORK=${PROJECT_BINARY_DIR}/solver_agreement_${set}_${every} -DEVERY=${every}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/solver_agreement.cmake)
  set_tests_properties(solver_agreement.${name} PROPERTIES TIMEOUT 3600 LABELS ${label})
endforeach()

# Every "docs/design.md §N" of the sources, tests, tools and documents names a
# section that docs/design.md has, and nothing cites the old "DESIGN §N".
add_test(NAME DesignDoc.EveryCitedSectionExists
         COMMAND bash ${PROJECT_SOURCE_DIR}/tools/check_design_citations.sh ${PROJECT_SOURCE_DIR})

# CI's check of the packages a build used fails when its tool is missing.
add_test(NAME ci.CheckInstallDepsFailsWithoutItsTool
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/ci/check_install_deps_test.sh ${PROJECT_SOURCE_DIR}
                 ${PROJECT_BINARY_DIR}/ci_check_install_deps)

# Every script under tools/ on a tiny input (tests/tools/smoke.cmake).
include(tools/smoke.cmake)
