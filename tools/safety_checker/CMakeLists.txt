# Independent safety checker: reads a run directory (docs/design.md §10) and verifies
# it. It shares no code with controller/ or src/ on purpose.
find_package(Threads REQUIRED)  # libfccp reads ahead on a thread

add_library(intman_safety_checker STATIC
  src/run_data.cpp
  src/checker.cpp
  src/report.cpp
  src/faults.cpp)
target_include_directories(intman_safety_checker PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(intman_safety_checker
  PRIVATE nlohmann_json::nlohmann_json fmt::fmt Threads::Threads)
target_compile_options(intman_safety_checker PRIVATE ${INTMAN_WARNINGS})

add_executable(intman-check src/main.cpp src/report_file.cpp)
target_link_libraries(intman-check PRIVATE intman_safety_checker CLI11::CLI11 fmt::fmt)
target_compile_options(intman-check PRIVATE ${INTMAN_WARNINGS})
# Beside `intman` in the build tree, so both are found in one place.
set_target_properties(intman-check PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
