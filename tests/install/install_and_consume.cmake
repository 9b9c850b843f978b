# cmake -DBUILD_DIR=... -DWORK=... -DSOURCE=... -DMODEL=... -DFDEM_SOURCE=... \
#       -P install_and_consume.cmake
# Installs the build tree into WORK/prefix (cmake --install), configures and
# builds the consumer project (tests/install/consumer) against it with
# find_package(fdem) and nothing else of fdem's, runs it, and runs the
# installed fdem program on MODEL: it must read the material library
# installed with it.
foreach(var BUILD_DIR WORK SOURCE MODEL FDEM_SOURCE)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "install_and_consume.cmake: -D${var}=... is required")
  endif()
endforeach()
file(REMOVE_RECURSE ${WORK})
set(prefix ${WORK}/prefix)

function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}):\n${out}\n${err}")
  endif()
  set(out "${out}" PARENT_SCOPE)
endfunction()

run("cmake --install" ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})
foreach(f bin/fdem share/fdem/materials.toml include/fdem/model/model.h
          include/fdem/core/version.h lib/cmake/fdem/fdemConfig.cmake
          lib/cmake/fdem/fdemTargets.cmake share/doc/fdem/LICENSE)
  if(NOT EXISTS ${prefix}/${f})
    message(FATAL_ERROR "cmake --install did not install ${f}")
  endif()
endforeach()
# Every header of the library (FDEM_SOURCE: fdem/, without the program's
# app/), and the generated version.h.
file(GLOB_RECURSE headers RELATIVE ${prefix}/include/fdem ${prefix}/include/fdem/*.h)
file(GLOB_RECURSE sources RELATIVE ${FDEM_SOURCE} ${FDEM_SOURCE}/*.h)
list(FILTER sources EXCLUDE REGEX "^app/")
list(APPEND sources core/version.h)
list(SORT headers)
list(SORT sources)
if(NOT headers STREQUAL sources)
  message(FATAL_ERROR "installed headers:\n${headers}\nthe library's:\n${sources}")
endif()

# The consumer, configured with the installed prefix only.
run("configuring the consumer" ${CMAKE_COMMAND} -S ${SOURCE} -B ${WORK}/consumer -G Ninja
    -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${prefix})
run("building the consumer" ${CMAKE_COMMAND} --build ${WORK}/consumer)
run("running the consumer" ${WORK}/consumer/consumer ${MODEL} 200)
message(STATUS "consumer:\n${out}")
if(NOT out MATCHES "library ${prefix}/share/fdem/materials[.]toml: [0-9]+ materials, T300/1034-C E1 = 146800 MPa")
  message(FATAL_ERROR "the consumer did not read the installed material library:\n${out}")
endif()
if(NOT out MATCHES "stepped 200 steps to t = [0-9.e+-]+ s: .* energy error ([0-9.e+-]+)")
  message(FATAL_ERROR "the consumer did not step the solver:\n${out}")
endif()

# The installed program, moved with its tree: reads the library next to it.
file(RENAME ${prefix} ${WORK}/moved)
run("the installed fdem" ${WORK}/moved/bin/fdem materials)
message(STATUS "installed fdem materials:\n${out}")
if(NOT out MATCHES "material library ${WORK}/moved/share/fdem/materials[.]toml [(][0-9]+ materials[)]")
  message(FATAL_ERROR "the installed fdem does not read the library installed with it:\n${out}")
endif()
