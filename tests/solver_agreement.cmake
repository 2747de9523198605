# The real-time solver (ipm) against the reference (Ipopt) on the saved
# instances of problems (10) and (12) from real streams (tests/data/README.md):
# every instance must agree (same status; objective within 1e-6 relative; every
# constraint within 1e-9). Arguments: -DINTMAN= -DARCHIVE= -DJSONL= (the file in
# the archive) -DWORK= -DEVERY=. The table in WORK is this test's own, from
# its last run: replaced (--overwrite).
file(MAKE_DIRECTORY "${WORK}")
if(NOT EXISTS "${WORK}/${JSONL}")
  file(ARCHIVE_EXTRACT INPUT "${ARCHIVE}" DESTINATION "${WORK}")
endif()
execute_process(
  COMMAND "${INTMAN}" replay "${WORK}/${JSONL}" --compare ipopt --quiet
          --every ${EVERY} --csv "${WORK}/agreement.csv" --overwrite
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message("${out}${err}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "ipm and Ipopt disagree on saved instances (exit ${rc}); see ${WORK}/agreement.csv")
endif()
