# Extract the files of the complete example of docs/model-file.md and run
# them: `fdem check` and `fdem run` must both succeed.
#
#   cmake -DFDEM=<fdem> -DDOC=docs/model-file.md -DDIR=<scratch folder> -P docs_example.cmake
#
# A file is the fenced code block that follows a line "<!-- file: NAME -->".

foreach(var FDEM DOC DIR)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "docs_example.cmake: -D${var}=... is required")
  endif()
endforeach()
file(REMOVE_RECURSE "${DIR}")
file(MAKE_DIRECTORY "${DIR}")
file(READ "${DOC}" doc)

foreach(name strip.geo strip.toml)
  set(marker "<!-- file: ${name} -->")
  string(FIND "${doc}" "${marker}" pos)
  if(pos LESS 0)
    message(FATAL_ERROR "${DOC}: no '${marker}'")
  endif()
  string(SUBSTRING "${doc}" ${pos} -1 rest)
  string(FIND "${rest}" "```" open)          # opening fence
  string(SUBSTRING "${rest}" ${open} -1 rest)
  string(FIND "${rest}" "\n" eol)            # end of the fence line
  math(EXPR start "${eol} + 1")
  string(SUBSTRING "${rest}" ${start} -1 rest)
  string(FIND "${rest}" "\n```" close)       # closing fence
  if(close LESS 0)
    message(FATAL_ERROR "${DOC}: the block of ${name} is not closed")
  endif()
  math(EXPR len "${close} + 1")
  string(SUBSTRING "${rest}" 0 ${len} body)
  file(WRITE "${DIR}/${name}" "${body}")
endforeach()

foreach(args "check;strip.toml" "run;strip.toml;--out;out;--quiet;--threads;1")
  execute_process(COMMAND "${FDEM}" ${args} WORKING_DIRECTORY "${DIR}"
                  RESULT_VARIABLE code ERROR_VARIABLE err TIMEOUT 60)
  string(REPLACE ";" " " text "${args}")
  if(NOT code EQUAL 0)
    message(FATAL_ERROR "fdem ${text} (in ${DIR}) exited with ${code}:\n${err}")
  endif()
  message(STATUS "fdem ${text}: exit 0")
endforeach()
foreach(f results.xdmf results.h5 history.csv energy.csv run.json)
  if(NOT EXISTS "${DIR}/out/${f}")
    message(FATAL_ERROR "the example run wrote no out/${f}")
  endif()
endforeach()
