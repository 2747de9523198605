# Cross-compiles the robot link and the firmware core for the ATmega32U4 (the 3pi+ 32U4) with
# Debian's gcc-avr and checks that it fits: 32 KB of flash (28 KB with the
# bootloader), 2.5 KB of RAM. Prints avr-size's figures.
#   cmake -DSOURCE_DIR=... -DWORK_DIR=... -P avr_build.cmake
find_program(AVR_GXX avr-g++ REQUIRED)
find_program(AVR_SIZE avr-size REQUIRED)
set(fw ${SOURCE_DIR}/firmware)
file(MAKE_DIRECTORY ${WORK_DIR})
execute_process(
  COMMAND ${AVR_GXX} -mmcu=atmega32u4 -Os -std=c++14 -Wall -Wextra -Werror -fno-exceptions
          -ffunction-sections -fdata-sections -Wl,--gc-sections -I${fw}/link -I${fw}/core
          ${fw}/link/link_protocol.cpp ${fw}/core/robot_core.cpp ${fw}/avr_size_probe.cpp
          -o ${WORK_DIR}/link_probe.elf
  RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "avr-g++ failed:\n${err}")
endif()
execute_process(COMMAND ${AVR_SIZE} -A ${WORK_DIR}/link_probe.elf OUTPUT_VARIABLE sizes)
string(REGEX MATCH "\\.text +([0-9]+)" _ "${sizes}")
set(text ${CMAKE_MATCH_1})
string(REGEX MATCH "\\.data +([0-9]+)" _ "${sizes}")
set(data ${CMAKE_MATCH_1})
string(REGEX MATCH "\\.bss +([0-9]+)" _ "${sizes}")
set(bss ${CMAKE_MATCH_1})
if(NOT data)
  set(data 0)
endif()
if(NOT bss)
  set(bss 0)
endif()
math(EXPR flash "${text} + ${data}")
math(EXPR ram "${data} + ${bss}")
message(STATUS "robot link and core on the ATmega32U4: flash ${flash} bytes of 28672, static RAM ${ram} bytes of 2560")
if(flash GREATER 28672 OR ram GREATER 2560)
  message(FATAL_ERROR "the link and core do not fit the ATmega32U4")
endif()
