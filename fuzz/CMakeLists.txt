# The fuzz targets of the parsers of outside data, built with clang's
# libFuzzer, ASan and UBSan apart from the main build (tools/fuzz.sh):
#   cmake -S fuzz -B build-fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++
#   cmake --build build-fuzz && build-fuzz/natnet_fuzz -runs=1000000 tests/data/natnet
#   build-fuzz/link_fuzz -runs=1000000
cmake_minimum_required(VERSION 3.25)
project(intman_fuzz CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "the fuzz targets need clang's libFuzzer: -DCMAKE_CXX_COMPILER=clang++")
endif()
find_package(fmt REQUIRED)
set(INTMAN_SRC ${CMAKE_CURRENT_SOURCE_DIR}/../src)
add_executable(natnet_fuzz natnet_fuzz.cpp ${INTMAN_SRC}/mocap/natnet.cpp)
target_include_directories(natnet_fuzz PRIVATE ${INTMAN_SRC})
target_compile_options(natnet_fuzz PRIVATE -g -O1 -fsanitize=fuzzer,address,undefined
  -fno-sanitize-recover=undefined)
target_link_options(natnet_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(natnet_fuzz PRIVATE fmt::fmt)
add_executable(link_fuzz link_fuzz.cpp ${CMAKE_CURRENT_SOURCE_DIR}/../firmware/link/link_protocol.cpp)
target_include_directories(link_fuzz PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../firmware/link)
target_compile_options(link_fuzz PRIVATE -g -O1 -fsanitize=fuzzer,address,undefined
  -fno-sanitize-recover=undefined)
target_link_options(link_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)

# The learned policy file (controller) and the replay buffer (training/).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(ZLIB REQUIRED)
set(INTMAN_CONTROLLER ${CMAKE_CURRENT_SOURCE_DIR}/../controller)
set(INTMAN_TRAINING ${CMAKE_CURRENT_SOURCE_DIR}/../training/src)
foreach(target policy_fuzz replay_fuzz)
  add_executable(${target} ${target}.cpp ${INTMAN_CONTROLLER}/src/learned_policy.cpp
    ${INTMAN_CONTROLLER}/src/robot_features.cpp ${INTMAN_CONTROLLER}/src/geometry.cpp)
  target_include_directories(${target} PRIVATE ${INTMAN_CONTROLLER}/include ${INTMAN_TRAINING})
  target_compile_options(${target} PRIVATE -g -O1 -fsanitize=fuzzer,address,undefined
    -fno-sanitize-recover=undefined)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${target} PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json)
endforeach()
# The NatNet decoder's target also prints and re-encodes what decodes.
target_sources(natnet_fuzz PRIVATE ${INTMAN_SRC}/mocap/natnet_json.cpp
  ${INTMAN_SRC}/mocap/natnet_encode.cpp)
target_link_libraries(natnet_fuzz PRIVATE nlohmann_json::nlohmann_json)
target_sources(replay_fuzz PRIVATE ${INTMAN_TRAINING}/replay_buffer.cpp
  ${INTMAN_TRAINING}/training_files.cpp)
target_link_libraries(replay_fuzz PRIVATE ZLIB::ZLIB)

# The recorded lab session (src/lab/lab_session.cpp), as a replay reads it.
add_executable(session_fuzz session_fuzz.cpp ${INTMAN_SRC}/lab/lab_session.cpp
  ${INTMAN_SRC}/mocap/natnet.cpp ${INTMAN_SRC}/mocap/natnet_encode.cpp
  ${INTMAN_SRC}/util/hex.cpp ${INTMAN_SRC}/util/input_error.cpp ${INTMAN_SRC}/world/backend.cpp)
target_include_directories(session_fuzz PRIVATE ${INTMAN_SRC} ${INTMAN_CONTROLLER}/include)
target_compile_options(session_fuzz PRIVATE -g -O1 -fsanitize=fuzzer,address,undefined
  -fno-sanitize-recover=undefined)
target_link_options(session_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(session_fuzz PRIVATE fmt::fmt nlohmann_json::nlohmann_json ZLIB::ZLIB
  Eigen3::Eigen)
