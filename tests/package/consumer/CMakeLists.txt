# A project outside IntMan that finds the installed package and links the controller.
cmake_minimum_required(VERSION 3.25)
project(IntManConsumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(IntMan 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE IntMan::controller)
