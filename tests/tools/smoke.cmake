# Every script under tools/ run on a tiny input by tests/tools/smoke.sh: one
# ctest each, "tools.<script>", a few seconds each. A report script reads what
# its campaign script wrote (a fixture). They test the scripts, not the
# binaries, so the sanitized build, which tests those, leaves them out.
if(INTMAN_SANITIZE)
  return()
endif()

# The programs the scripts call beyond the build's own, which
# scripts/install-deps.sh installs; found here so that CI's check of that
# script (it reads CMakeCache.txt) holds it to them.
foreach(program jq gnuplot python3 ctags time)
  string(TOUPPER ${program} var)
  find_program(INTMAN_SMOKE_${var} ${program})
  if(NOT INTMAN_SMOKE_${var})
    message(WARNING "tools.* smoke tests: no ${program} (scripts/install-deps.sh installs it)")
  endif()
endforeach()

set(INTMAN_SMOKE_WORK ${PROJECT_BINARY_DIR}/tools_smoke)
# One test per script found, so that a new script without a case in smoke.sh
# is a failing test ("no smoke test of that name").
file(GLOB INTMAN_SMOKE_SCRIPTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tools/*.sh
     ${PROJECT_SOURCE_DIR}/tools/*.py)
# A report script reads what its campaign script wrote: report:campaign.
set(INTMAN_SMOKE_NEEDS lab_snapshot_report:lab_snapshots learning_table:learning_compare
    stream_campaign_report:stream_campaign tracking_error_report:tracking_error_sweep
    fault_campaign_report:fault_campaign general_policy_report:general_policy_compare)
foreach(script IN LISTS INTMAN_SMOKE_SCRIPTS)
  get_filename_component(name ${script} NAME_WE)
  if(name STREQUAL "fuzz")
    continue()  # below
  endif()
  set(setup_dir "")
  set(properties TIMEOUT 120 LABELS tools)
  foreach(pair IN LISTS INTMAN_SMOKE_NEEDS)
    string(REPLACE ":" ";" pair ${pair})
    list(GET pair 0 report)
    list(GET pair 1 campaign)
    if(name STREQUAL report)
      set(setup_dir ${INTMAN_SMOKE_WORK}/${campaign})
      list(APPEND properties FIXTURES_REQUIRED tools.${campaign})
    elseif(name STREQUAL campaign)
      list(APPEND properties FIXTURES_SETUP tools.${name})
    endif()
  endforeach()
  add_test(NAME tools.${name}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/smoke.sh ${name} ${PROJECT_SOURCE_DIR}
                   $<TARGET_FILE_DIR:intman> ${INTMAN_SMOKE_WORK}/${name} ${setup_dir})
  set_tests_properties(tools.${name} PROPERTIES ${properties})
endforeach()
# The lab in real time binds lab/realtime.toml's UDP ports on this host.
set_tests_properties(tools.lab_realtime PROPERTIES RESOURCE_LOCK lab_realtime_ports)

# tools/fuzz.sh builds its clang/libFuzzer targets first (minutes, kept in the
# build tree between runs): opt-in (ctest --test-dir build -L opt-in -R tools.fuzz).
add_test(NAME tools.fuzz
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/smoke.sh fuzz ${PROJECT_SOURCE_DIR}
                 $<TARGET_FILE_DIR:intman> ${INTMAN_SMOKE_WORK}/fuzz ${PROJECT_BINARY_DIR}/fuzz-smoke)
set_tests_properties(tools.fuzz PROPERTIES TIMEOUT 1800 LABELS "tools;opt-in" SKIP_RETURN_CODE 77)
