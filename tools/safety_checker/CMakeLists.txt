# Independent safety checker (shares no code with controller/).
add_library(intman_safety_checker STATIC checker_placeholder.cpp)
add_executable(intman-check main_placeholder.cpp)
