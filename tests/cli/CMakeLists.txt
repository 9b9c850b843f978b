# tests/cli: the `fdem` program run as a user runs it.
#
# Every bad-input case runs the real binary on a small model of
# tests/data/cli/ and checks BOTH the specific exit code (fdem/core/error.h:
# 2 bad input, 3 diverged, 4 interrupted) AND that the one-line message on
# stderr names the file, key and value (expect_failure.cmake). Runs that
# write results are followed by a check of the output folder
# (check_outputs.py, needs h5py: /usr/bin/python3 by default).
#
#   ctest -L cli --output-on-failure

set(FDEM_CLI_DATA ${PROJECT_SOURCE_DIR}/tests/data/cli)
set(FDEM_CLI_OUT ${CMAKE_CURRENT_BINARY_DIR}/out)
set(FDEM_CLI_SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/expect_failure.cmake)

set(FDEM_TEST_PYTHON /usr/bin/python3 CACHE FILEPATH
    "Python with h5py and numpy for the output checks of the CLI tests")
execute_process(COMMAND ${FDEM_TEST_PYTHON} -c "import h5py, numpy"
                RESULT_VARIABLE _fdem_py_ok OUTPUT_QUIET ERROR_QUIET)
if(NOT _fdem_py_ok EQUAL 0)
  message(WARNING "${FDEM_TEST_PYTHON} cannot import h5py and numpy: the CLI output checks "
                  "and the interrupt test are not registered (set FDEM_TEST_PYTHON)")
endif()

# fdem_cli_test(NAME CODE REGEX [ONE_LINE OFF] [CLEAN dir] [FIXTURE f] ARGS arg...)
# One ctest test "cli.NAME": `fdem ARGS...` must exit with CODE and its stderr
# must match REGEX (see expect_failure.cmake). CLEAN: an output folder removed
# first; FIXTURE: the test sets up fixture f (its output is checked by
# another test).
function(fdem_cli_test name code regex)
  cmake_parse_arguments(ARG "" "ONE_LINE;CLEAN;FIXTURE" "ARGS;ENVIRONMENT" ${ARGN})
  set(extra "")
  if(DEFINED ARG_ONE_LINE)
    list(APPEND extra "-DONE_LINE=${ARG_ONE_LINE}")
  endif()
  if(ARG_CLEAN)
    list(APPEND extra "-DCLEAN_DIR=${ARG_CLEAN}")
  endif()
  set(cmd "$<TARGET_FILE:fdem_cli>;${ARG_ARGS}")
  add_test(NAME cli.${name}
           COMMAND ${CMAKE_COMMAND} "-DCMD=${cmd}" "-DEXPECT_CODE=${code}" "-DREGEX=${regex}"
                   ${extra} -P ${FDEM_CLI_SCRIPT}
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(cli.${name} PROPERTIES LABELS cli TIMEOUT 60)
  if(ARG_FIXTURE)
    set_tests_properties(cli.${name} PROPERTIES FIXTURES_SETUP ${ARG_FIXTURE})
  endif()
  if(ARG_ENVIRONMENT)
    set_tests_properties(cli.${name} PROPERTIES ENVIRONMENT "${ARG_ENVIRONMENT}")
  endif()
endfunction()

# fdem_cli_output_test(NAME FIXTURE DIR STATUS [PROBES a,b] [DIM 2|3]
#                      [ENERGY_ERROR limit [ENERGY_FROM station]])
# check_outputs.py on the folder written by the test that sets up FIXTURE.
# DIM: the dimension the output must have (default: whatever its mesh has).
# ENERGY_ERROR: the largest energy_error allowed over the run (rows from
# station ENERGY_FROM, default 100, on, and the last row).
function(fdem_cli_output_test name fixture dir status)
  cmake_parse_arguments(ARG "" "PROBES;DIM;ENERGY_ERROR;ENERGY_FROM" "" ${ARGN})
  if(NOT _fdem_py_ok EQUAL 0)
    return()
  endif()
  set(probes "")
  if(ARG_PROBES)
    set(probes --probes ${ARG_PROBES})
  endif()
  if(ARG_DIM)
    list(APPEND probes --dim ${ARG_DIM})
  endif()
  if(ARG_ENERGY_ERROR)
    list(APPEND probes --max-energy-error ${ARG_ENERGY_ERROR})
  endif()
  if(ARG_ENERGY_FROM)
    list(APPEND probes --energy-from ${ARG_ENERGY_FROM})
  endif()
  add_test(NAME cli.${name}
           COMMAND ${FDEM_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_outputs.py ${dir}
                   --status ${status} ${probes})
  set_tests_properties(cli.${name} PROPERTIES LABELS cli TIMEOUT 60
                       FIXTURES_REQUIRED ${fixture})
endfunction()

set(D ${FDEM_CLI_DATA})

# --- Positive: check and a tiny run succeed and write every result file. ---
fdem_cli_test(check_ok 0 "mesh .*rect[.]geo: [0-9]+ nodes, [0-9]+ triangles, 1 parts.*stable dt [0-9.e+-]+ s"
              ARGS check ${D}/good.toml)
fdem_cli_test(run_ok 0 "done: [0-9]+ steps in .*final energy error"
              CLEAN ${FDEM_CLI_OUT}/run_ok FIXTURE cli_run_ok
              ARGS run ${D}/good.toml --out ${FDEM_CLI_OUT}/run_ok --threads 1)
# Energy limits: about 3x the largest energy_error measured (from station
# 100 on, and the last row), written beside each.
fdem_cli_output_test(run_ok_outputs cli_run_ok ${FDEM_CLI_OUT}/run_ok completed PROBES tip,middle
                     ENERGY_ERROR 2.5e-3) # measured 8.2e-4 (62 steps: the last row)

# --- Bad input: exit code 2 and a one-line message naming file, key, value. ---
fdem_cli_test(malformed_toml 2 "bad_syntax[.]toml:2:[0-9]+: TOML syntax error: "
              ARGS check ${D}/bad_syntax.toml)
fdem_cli_test(missing_model_file 2 "no_such_model[.]toml: file does not exist"
              ARGS check ${D}/no_such_model.toml)
fdem_cli_test(unknown_key_top 2 "unknown_key_top[.]toml:2:[0-9]+: unknown key 'titel'"
              ARGS check ${D}/unknown_key_top.toml)
fdem_cli_test(unknown_key_nested 2 "unknown_key_nested[.]toml:11:[0-9]+: unknown key 'time[.]ends'"
              ARGS check ${D}/unknown_key_nested.toml)
fdem_cli_test(unknown_key_part 2 "unknown_key_part[.]toml:8:[0-9]+: unknown key 'parts.0.[.]colour'"
              ARGS check ${D}/unknown_key_part.toml)
fdem_cli_test(missing_mesh 2
              "missing_mesh[.]toml:2:[0-9]+: mesh = 'no_such_mesh[.]msh': mesh file [^ ]*no_such_mesh[.]msh does not exist"
              ARGS check ${D}/missing_mesh.toml)
fdem_cli_test(missing_group 2
              "missing_group[.]toml:5:[0-9]+: parts.0.[.]group = 'plates': mesh [^ ]*rect[.]geo has no physical group of that name [(]it has: .*plate"
              ARGS check ${D}/missing_group.toml)
fdem_cli_test(unknown_material 2
              "unknown_material[.]toml:6:[0-9]+: parts.0.[.]material = 'unobtainium': unknown material [(]known: .*aluminium"
              ARGS check ${D}/unknown_material.toml)
fdem_cli_test(bad_kinematics 2
              "bad_kinematics[.]toml:[0-9]+:[0-9]+: kinematics = 'large': must be .auto., .finite. [(]total Lagrangian[)] or .small. [(]linear[)]"
              ARGS check ${D}/bad_kinematics.toml)
# Bonded interfaces (issue 3): a model that runs, and bad input.
fdem_cli_test(interface_ok 0 "done: [0-9]+ steps in .*final energy error"
              CLEAN ${FDEM_CLI_OUT}/interface_ok FIXTURE cli_interface_ok
              ARGS run ${D}/interface_ok.toml --out ${FDEM_CLI_OUT}/interface_ok --threads 1)
fdem_cli_output_test(interface_ok_outputs cli_interface_ok ${FDEM_CLI_OUT}/interface_ok completed
                     PROBES crack_upper,crack_lower ENERGY_ERROR 4.5e-3) # measured 1.5e-3
fdem_cli_test(interface_no_bonds 2
              "interface_no_bonds[.]toml: interfaces.0. between bodies 'lower' and 'upper': no boundary node lies within tolerance = 0[.]01 mm"
              ARGS check ${D}/interface_no_bonds.toml)
fdem_cli_test(interface_zero_penalty 2
              "interface_zero_penalty[.]toml:[0-9]+:[0-9]+: interfaces.0.[.]penalty = 0: must be positive"
              ARGS check ${D}/interface_zero_penalty.toml)
fdem_cli_test(interface_negative_strength 2
              "interface_negative_strength[.]toml:[0-9]+:[0-9]+: interfaces.0.[.]normal_strength = -5: must be positive"
              ARGS check ${D}/interface_negative_strength.toml)
fdem_cli_test(interface_crack_off_interface 2
              "interface_crack_off_interface[.]toml: interfaces.0.[.]initial_crack lies on none of the interface's bonds"
              ARGS check ${D}/interface_crack_off_interface.toml)
# Contact between bodies (issue 3): unknown body, non-positive penalty, negative friction.
fdem_cli_test(contact_unknown_body 2
              "contact_unknown_body[.]toml:[0-9]+:[0-9]+: contact.0.[.]bodies = .*: no body named 'ghost' [(]bodies: continuum[)]"
              ARGS check ${D}/contact_unknown_body.toml)
fdem_cli_test(contact_zero_penalty 2
              "contact_zero_penalty[.]toml:[0-9]+:[0-9]+: contact.0.[.]normal_penalty = 0: must be positive"
              ARGS check ${D}/contact_zero_penalty.toml)
fdem_cli_test(contact_negative_friction 2
              "contact_negative_friction[.]toml:[0-9]+:[0-9]+: contact.0.[.]friction = -0[.]2: must be >= 0"
              ARGS check ${D}/contact_negative_friction.toml)
fdem_cli_test(nonpositive_modulus 2
              "nonpositive_modulus[.]toml:6:[0-9]+: materials[.]rubber[.]E = -5: must be positive"
              ARGS check ${D}/nonpositive_modulus.toml)
fdem_cli_test(nonpositive_density 2
              "nonpositive_density[.]toml:8:[0-9]+: materials[.]ghost[.]rho = 0: must be positive"
              ARGS check ${D}/nonpositive_density.toml)
fdem_cli_test(orthotropic_not_positive_definite 2
              "orthotropic_nu12[.]toml:10:[0-9]+: materials[.]bad_ply[.]nu12 = 4: stiffness is not positive definite: nu12.2 must be below E11/E22 = 10"
              ARGS check ${D}/orthotropic_nu12.toml)
fdem_cli_test(orthotropic_3d_not_positive_definite 2
              "orthotropic_3d[.]toml:[0-9]+:[0-9]+: materials[.]bad_ply: material 'bad_ply': stiffness is not positive definite: .* = -[0-9.]+ must be positive"
              ARGS check ${D}/orthotropic_3d.toml)
fdem_cli_test(negative_thickness 2
              "negative_thickness[.]toml:7:[0-9]+: parts.0.[.]thickness = -1: must be positive"
              ARGS check ${D}/negative_thickness.toml)
fdem_cli_test(bad_time_function 2
              "bad_function[.]toml:10:[0-9]+: functions[.]pulse[.]t = .*: times must be strictly increasing"
              ARGS check ${D}/bad_function.toml)
fdem_cli_test(load_on_missing_group 2
              "load_missing_group[.]toml:11:[0-9]+: loads.0.[.]group = 'tip': mesh [^ ]*rect[.]geo has no physical group of that name"
              ARGS check ${D}/load_missing_group.toml)
# One clockwise triangle among counter-clockwise ones in one surface entity:
# the reader keeps it, the element set refuses it (centroid (5/3, 1/3)).
fdem_cli_test(inverted_element 2
              "tangled[.]msh: triangle 4 [(]nodes 2 6 3[)] of surface 1 is inverted or degenerate [(]signed area -0[.]5"
              ARGS check ${D}/tangled.toml)
fdem_cli_test(inverted_element_run 2 "tangled[.]msh: triangle 4 .* is inverted or degenerate"
              CLEAN ${FDEM_CLI_OUT}/inverted_element_run
              ARGS run ${D}/tangled.toml --out ${FDEM_CLI_OUT}/inverted_element_run --quiet)
fdem_cli_test(dt_above_stable_limit 2
              "dt_too_large[.]toml:[0-9]+:[0-9]+: time[.]dt = 1e-06 exceeds the stable limit [0-9.e+-]+ s [(]set by element [0-9]+.*use dt <= [0-9.e+-]+ or leave dt out"
              ARGS check ${D}/dt_too_large.toml)
fdem_cli_test(dt_above_stable_limit_run 2
              "dt_too_large[.]toml:[0-9]+:[0-9]+: time[.]dt = 1e-06 exceeds the stable limit [0-9.e+-]+ s"
              CLEAN ${FDEM_CLI_OUT}/dt_above_stable_limit_run
              ARGS run ${D}/dt_too_large.toml --out ${FDEM_CLI_OUT}/dt_above_stable_limit_run --quiet)
# Command-line errors are CLI11's own messages (several lines, no "error: ").
fdem_cli_test(command_line_missing_model 2 "model is required" ONE_LINE OFF ARGS run)
fdem_cli_test(command_line_negative_threads 2 "--threads" ONE_LINE OFF
              ARGS run ${D}/good.toml --threads -3)
fdem_cli_test(material_library_missing 2 "no_such_library[.]toml: file does not exist"
              ENVIRONMENT FDEM_MATERIAL_LIBRARY=${D}/no_such_library.toml
              ARGS materials)

# --- The complete example of docs/model-file.md is a valid model. ---
add_test(NAME cli.docs_example
         COMMAND ${CMAKE_COMMAND} "-DFDEM=$<TARGET_FILE:fdem_cli>"
                 -DDOC=${PROJECT_SOURCE_DIR}/docs/model-file.md
                 -DDIR=${FDEM_CLI_OUT}/docs_example -P ${CMAKE_CURRENT_SOURCE_DIR}/docs_example.cmake)
set_tests_properties(cli.docs_example PROPERTIES LABELS cli TIMEOUT 60)
fdem_cli_output_test(docs_example_outputs cli_docs_example ${FDEM_CLI_OUT}/docs_example/out
                     completed PROBES tip,middle ENERGY_ERROR 5e-3) # measured 1.7e-3
set_tests_properties(cli.docs_example PROPERTIES FIXTURES_SETUP cli_docs_example)

# --- A run that blows up: exit code 3, the step named, complete output. ---
# check_stability = false and dt = 2x the stable limit.
fdem_cli_test(diverged_run 3
              "blowup[.]toml: run diverged at step [0-9]+ [(]t = [0-9.e+-]+ s[)]: .*results up to the last good output were kept"
              CLEAN ${FDEM_CLI_OUT}/diverged_run FIXTURE cli_diverged_run
              ARGS run ${D}/blowup.toml --out ${FDEM_CLI_OUT}/diverged_run --quiet --threads 1)
fdem_cli_output_test(diverged_run_outputs cli_diverged_run ${FDEM_CLI_OUT}/diverged_run diverged
                     PROBES tip)

# A blow-up within a few dozen steps (dt = 30x the stable limit, 37 steps)
# must be caught too, also when the run ends before the persistence window.
fdem_cli_test(diverged_short_run 3 "blowup_short[.]toml: run diverged at step [0-9]+"
              CLEAN ${FDEM_CLI_OUT}/diverged_short_run
              ARGS run ${D}/blowup_short.toml --out ${FDEM_CLI_OUT}/diverged_short_run --quiet)

# --- An interrupted run: SIGINT after about 1 s (SIGTERM after 0.5 s), exit
# code 4, complete output. ---
if(_fdem_py_ok EQUAL 0)
  add_test(NAME cli.interrupted_run
           COMMAND ${FDEM_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/interrupt_run.py
                   $<TARGET_FILE:fdem_cli> ${D}/interrupt.toml ${FDEM_CLI_OUT}/interrupted_run
                   --signal INT --after 1.0)
  set_tests_properties(cli.interrupted_run PROPERTIES LABELS cli TIMEOUT 90)
  add_test(NAME cli.terminated_run
           COMMAND ${FDEM_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/interrupt_run.py
                   $<TARGET_FILE:fdem_cli> ${D}/interrupt.toml ${FDEM_CLI_OUT}/terminated_run
                   --signal TERM --after 0.5)
  set_tests_properties(cli.terminated_run PROPERTIES LABELS cli TIMEOUT 90)
  # A frame at almost every step: the interrupted station must not be
  # written twice (no duplicate /step/<i> or XDMF grid).
  add_test(NAME cli.interrupted_run_frame_each_step
           COMMAND ${FDEM_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/interrupt_run.py
                   $<TARGET_FILE:fdem_cli> ${D}/interrupt_frames.toml
                   ${FDEM_CLI_OUT}/interrupted_run_frame_each_step --signal INT --after 0.5)
  set_tests_properties(cli.interrupted_run_frame_each_step PROPERTIES LABELS cli TIMEOUT 90)
endif()
# Intra-ply failure (Hoffman, issue 4): a model that runs, and bad input.
fdem_cli_test(failure_ok 0 "done: [0-9]+ steps in .*final energy error"
              CLEAN ${FDEM_CLI_OUT}/failure_ok FIXTURE cli_failure_ok
              ARGS run ${D}/failure_ok.toml --out ${FDEM_CLI_OUT}/failure_ok --threads 1)
fdem_cli_output_test(failure_ok_outputs cli_failure_ok ${FDEM_CLI_OUT}/failure_ok completed
                     ENERGY_ERROR 4e-3) # measured 1.4e-3
# Intra-ply failure with the Hashin law (issue 15): a 2D strip split by
# its cracks and a 3D strip of wedges separated along them, through the
# CLI; the files and the energy audit (check_outputs.py) and what failed,
# how much it dissipated per unit crack area and the fragments
# (check_ply_failure.py) are checked. A crack through the 2 mm x 1 mm strip
# dissipates at least G A = 4 N mm; measured 2.13 G A in 2D (8 cracks: the
# strip breaks in 3 pieces) and 1.14 G A in 3D; upper limits 3.5 and 1.45.
fdem_cli_test(hashin_2d 0 "done: [0-9]+ steps in .*final energy error"
              CLEAN ${FDEM_CLI_OUT}/hashin_2d FIXTURE cli_hashin_2d
              ARGS run ${D}/hashin_2d.toml --out ${FDEM_CLI_OUT}/hashin_2d --threads 1)
fdem_cli_output_test(hashin_2d_outputs cli_hashin_2d ${FDEM_CLI_OUT}/hashin_2d completed
                     ENERGY_ERROR 7e-3) # measured 2.3e-3
fdem_cli_test(hashin_3d 0 "done: [0-9]+ steps in .*final energy error"
              CLEAN ${FDEM_CLI_OUT}/hashin_3d FIXTURE cli_hashin_3d
              ARGS run ${D}/hashin_3d.toml --out ${FDEM_CLI_OUT}/hashin_3d --threads 1)
fdem_cli_output_test(hashin_3d_outputs cli_hashin_3d ${FDEM_CLI_OUT}/hashin_3d completed DIM 3
                     ENERGY_ERROR 3e-3) # measured 1.0e-3
if(_fdem_py_ok EQUAL 0)
  foreach(dim 2d 3d)
    if(dim STREQUAL "2d")
      set(upper 3.5)
    else()
      set(upper 1.45)
    endif()
    add_test(NAME cli.hashin_${dim}_failure
             COMMAND ${FDEM_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_ply_failure.py
                     ${FDEM_CLI_OUT}/hashin_${dim} --crack-area 2 --fracture-energy 2
                     --dissipation 1 ${upper} --fragments 2 --mode matrix)
    set_tests_properties(cli.hashin_${dim}_failure PROPERTIES LABELS cli TIMEOUT 60
                         FIXTURES_REQUIRED cli_hashin_${dim})
  endforeach()
endif()
fdem_cli_test(hashin_bad_alpha 2
              "hashin_bad_alpha[.]toml:[0-9]+:[0-9]+: parts.0.[.]failure[.]alpha = 2: must lie in .0, 1.: the weight of the shear in the fibre tension criterion"
              ARGS check ${D}/hashin_bad_alpha.toml)
fdem_cli_test(failure_no_strength 2
              "failure_no_strength[.]toml:[0-9]+:[0-9]+: parts.0.[.]failure: material 'aluminium': strength Xt = 0 must be positive"
              ARGS check ${D}/failure_no_strength.toml)
fdem_cli_test(failure_zero_energy 2
              "failure_zero_energy[.]toml:[0-9]+:[0-9]+: parts.0.[.]failure[.]fracture_energy_matrix = 0: must be positive"
              ARGS check ${D}/failure_zero_energy.toml)
fdem_cli_test(failure_unknown_model 2
              "failure_unknown_model[.]toml:[0-9]+:[0-9]+: parts.0.[.]failure[.]model = 'tsai-wu': must be 'hoffman' or 'hashin' [(]the intra-ply failure laws[)]"
              ARGS check ${D}/failure_unknown_model.toml)
fdem_cli_test(failure_nonconvex 2
              "failure_nonconvex[.]toml:[0-9]+:[0-9]+: parts.0.[.]failure: material 'weird': the Hoffman surface is not convex and closed: its quadratic part has the eigenvalue -0[.]0388"
              ARGS check ${D}/failure_nonconvex.toml)
fdem_cli_test(failure_no_self_contact 2
              "failure_no_self_contact[.]toml:[0-9]+:[0-9]+: part .plate.: failure[.]crack forms cracks, so body .continuum. needs a [[][[]contact[]][]] with itself"
              ARGS check ${D}/failure_no_self_contact.toml)
fdem_cli_test(failure_snap_back 2
              "rect[.]geo: part .plate.: element [0-9]+ [(]centroid [(].*[)][)] has the band width [(]width across the crack[)] = [0-9.]+ mm, above the largest 0[.]0691[0-9]* mm for which the matrix softening [(]fracture energy 0[.]1 N/mm[)] does not snap back"
              ARGS check ${D}/failure_snap_back.toml)

# --- 3D models (solid3d_*): volumes of tetrahedra, wedges and hexahedra. ---
# A two-ply plate of wedges and hexahedra (a Mixed topology) under a
# triangular traction pulse on its top face, and half a cube of tetrahedra
# (one cell type) dropped on a slab: contact with friction, a symmetry plane.
fdem_cli_test(solid3d_check 0
              "mesh .*solid3d_plate[.]geo: [0-9]+ nodes, [0-9]+ wedge6, [0-9]+ hexahedron8, 2 parts.*stable dt [0-9.e+-]+ s"
              ARGS check ${D}/solid3d_plate.toml)
fdem_cli_test(solid3d_plate_run 0 "done: [0-9]+ steps in .*final energy error"
              CLEAN ${FDEM_CLI_OUT}/solid3d_plate FIXTURE cli_solid3d_plate
              ARGS run ${D}/solid3d_plate.toml --out ${FDEM_CLI_OUT}/solid3d_plate --threads 1)
fdem_cli_output_test(solid3d_plate_outputs cli_solid3d_plate ${FDEM_CLI_OUT}/solid3d_plate
                     completed PROBES tip,middle DIM 3 ENERGY_ERROR 1.1e-2) # measured 3.7e-3 (35 steps)
fdem_cli_test(solid3d_block_run 0 "done: [0-9]+ steps in .*final energy error"
              CLEAN ${FDEM_CLI_OUT}/solid3d_block FIXTURE cli_solid3d_block
              ARGS run ${D}/solid3d_block.toml --out ${FDEM_CLI_OUT}/solid3d_block --threads 1)
# The block dropped on the slab: contact chatter (docs/verification.md).
fdem_cli_output_test(solid3d_block_outputs cli_solid3d_block ${FDEM_CLI_OUT}/solid3d_block
                     completed PROBES cube_bottom DIM 3 ENERGY_ERROR 3.4e-2) # measured 1.12e-2
# The 3D example of docs/model-file.md ("3D models"): its two files
# (the code blocks after "<!-- file: plate3d.geo -->" and "<!-- file:
# plate3d.toml -->") are extracted and run.
if(_fdem_py_ok EQUAL 0)
  set(_fdem_extract_and_run [=[
import os, re, subprocess, sys
doc, fdem, out = sys.argv[1:4]
text = open(doc).read()
os.makedirs(out, exist_ok=True)
for name in ("plate3d.geo", "plate3d.toml"):
    m = re.search(r"<!-- file: " + re.escape(name) + r" -->\s*```[^\n]*\n(.*?)\n```", text, re.S)
    if not m:
        sys.exit(f"{doc}: no code block after <!-- file: {name} -->")
    with open(os.path.join(out, name), "w") as f:
        f.write(m.group(1) + "\n")
model = os.path.join(out, "plate3d.toml")
for cmd in (["check", model], ["run", model, "--out", os.path.join(out, "out"), "--quiet", "--threads", "1"]):
    r = subprocess.run([fdem] + cmd)
    if r.returncode != 0:
        sys.exit(f"fdem {cmd[0]} {model}: exit code {r.returncode}")
]=])
  add_test(NAME cli.solid3d_docs_example
           COMMAND ${FDEM_TEST_PYTHON} -c "${_fdem_extract_and_run}"
                   ${PROJECT_SOURCE_DIR}/docs/model-file.md $<TARGET_FILE:fdem_cli>
                   ${FDEM_CLI_OUT}/solid3d_docs_example)
  set_tests_properties(cli.solid3d_docs_example PROPERTIES LABELS cli TIMEOUT 60
                       FIXTURES_SETUP cli_solid3d_docs_example)
  fdem_cli_output_test(solid3d_docs_example_outputs cli_solid3d_docs_example
                       ${FDEM_CLI_OUT}/solid3d_docs_example/out completed PROBES tip,middle DIM 3
                       ENERGY_ERROR 8.5e-3) # measured 2.8e-3
endif()
# Bad 3D input: exit code 2 and one line naming file, key and value.
fdem_cli_test(solid3d_thickness 2
              "solid3d_thickness[.]toml:11:[0-9]+: parts.1.[.]thickness = 1: is for 2D meshes. a 3D part's thickness is that of its mesh"
              ARGS check ${D}/solid3d_thickness.toml)
fdem_cli_test(solid3d_interface 0
              "mesh .*solid3d_plate[.]geo: [0-9]+ nodes, .*2 parts.*stable dt [0-9.e+-]+ s"
              ARGS check ${D}/solid3d_interface.toml)
fdem_cli_test(solid3d_failure 2
              "solid3d_failure[.]toml: crack = .split. needs plies of one wedge layer each, extruded along [+]z [(].*solid3d_plate[.]geo: wedge [0-9]+: node [0-9]+ is a bottom node of it and a top node of another wedge"
              ARGS check ${D}/solid3d_failure.toml)
fdem_cli_test(solid3d_surface_part 2
              "solid3d_surface_part[.]toml:8:[0-9]+: parts.1.[.]group = 'top': a part must be a volume physical group with cells [(]the mesh is 3D[)]"
              ARGS check ${D}/solid3d_surface_part.toml)
fdem_cli_test(solid3d_symmetry_not_planar 2
              "solid3d_symmetry_not_planar[.]toml:14:[0-9]+: boundary.0.[.]group = 'clamp_and_top': a symmetry group must lie on a plane x, y or z = const"
              ARGS check ${D}/solid3d_symmetry_not_planar.toml)
fdem_cli_test(solid3d_probe_2d_at 2
              "solid3d_probe_2d_at[.]toml:18:[0-9]+: probes.0.[.]at = [[]20, 5[]]: must have 3 entries, has 2"
              ARGS check ${D}/solid3d_probe_2d_at.toml)

# --- The plate case of paper section 8.2 (examples/plate_impact): the
# bundled model runs, its outputs are valid, and workflows/plate_maps.py
# draws the per-ply and per-interface maps and passes its checks (energy
# error below 2%, the booked energy accounts bounded, the delaminations next
# to the ply cracks, the orientation of any line crack within 10 degrees of
# the fibres). Its symmetry conditions are tested against the full plate by
# cli.plate_symmetry (plate_symmetry.cmake). docs/plate-case.md has the
# results.
fdem_cli_test(plate_case 0 "done: [0-9]+ steps in .*final energy error"
              CLEAN ${FDEM_CLI_OUT}/plate FIXTURE cli_plate
              ARGS run ${PROJECT_SOURCE_DIR}/examples/plate_impact/plate.toml
                   --out ${FDEM_CLI_OUT}/plate --threads 1)
set_tests_properties(cli.plate_case PROPERTIES TIMEOUT 300)
fdem_cli_output_test(plate_case_outputs cli_plate ${FDEM_CLI_OUT}/plate completed
                     PROBES centre_top,centre_bottom DIM 3 ENERGY_ERROR 1.8e-2) # measured 5.85e-3
execute_process(COMMAND ${FDEM_TEST_PYTHON} -c "import h5py, numpy, matplotlib"
                RESULT_VARIABLE _fdem_mpl_ok OUTPUT_QUIET ERROR_QUIET)
if(_fdem_mpl_ok EQUAL 0)
  add_test(NAME cli.plate_case_maps
           COMMAND ${FDEM_TEST_PYTHON} ${PROJECT_SOURCE_DIR}/workflows/plate_maps.py
                   ${FDEM_CLI_OUT}/plate --check)
  set_tests_properties(cli.plate_case_maps PROPERTIES LABELS cli TIMEOUT 120
                       FIXTURES_REQUIRED cli_plate)
endif()

# The same plate with Hashin's criteria (examples/plate_impact/plate_hashin.toml;
# docs/plate-case.md, "The same plate with Hashin's criteria"): the Hashin law
# runs from a model file on the bundled case (24 s on one core, 64 s busy). The maps
# are drawn without --check (it passes now that no ply has a line crack; with
# the max rule its crack orientation check took the crushed cells of ply 4
# under the load for a line crack 80 deg off the fibres). The outputs check
# includes fracture.min_jacobian > 0 (measured 0.52). check_plate_failure.py: every
# failed cell failed in the matrix mode, plies 4 and 5 have failed and cracked
# cells, at least 3 cracks (measured 6), the law's dissipation per band area of
# the failed cells 0.75 to 1.5 G (measured 1.06: a dissipation booked twice or
# by half, or with the fibre energy, fails; Hoffman's run gives 2.29) and no
# abrupt release (Hashin's failing points dissipate all they hold: measured 0;
# Hoffman's run 14.2 N mm).
fdem_cli_test(plate_hashin 0 "done: [0-9]+ steps in .*final energy error"
              CLEAN ${FDEM_CLI_OUT}/plate_hashin FIXTURE cli_plate_hashin
              ARGS run ${PROJECT_SOURCE_DIR}/examples/plate_impact/plate_hashin.toml
                   --out ${FDEM_CLI_OUT}/plate_hashin --threads 1)
set_tests_properties(cli.plate_hashin PROPERTIES TIMEOUT 110)
fdem_cli_output_test(plate_hashin_outputs cli_plate_hashin ${FDEM_CLI_OUT}/plate_hashin completed
                     PROBES centre_top,centre_bottom DIM 3 ENERGY_ERROR 2.2e-2) # measured 7.6e-3
if(_fdem_py_ok EQUAL 0)
  add_test(NAME cli.plate_hashin_failure
           COMMAND ${FDEM_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_plate_failure.py
                   ${FDEM_CLI_OUT}/plate_hashin --fracture-energy 4 --angles 90,0,90,0,90
                   --plies 4,5 --ratio 0.75 1.5 --cracks 3 --max-abrupt-release 1e-12)
  set_tests_properties(cli.plate_hashin_failure PROPERTIES LABELS cli TIMEOUT 60
                       FIXTURES_REQUIRED cli_plate_hashin)
endif()
if(_fdem_mpl_ok EQUAL 0)
  add_test(NAME cli.plate_hashin_maps
           COMMAND ${FDEM_TEST_PYTHON} ${PROJECT_SOURCE_DIR}/workflows/plate_maps.py
                   ${FDEM_CLI_OUT}/plate_hashin)
  set_tests_properties(cli.plate_hashin_maps PROPERTIES LABELS cli TIMEOUT 120
                       FIXTURES_REQUIRED cli_plate_hashin)
endif()

# The full-DE variant of the plate (the reference of the screen's cost,
# docs/screen.md): the model reads and meshes. Its run (35 s on one core)
# is labelled long.
fdem_cli_test(plate_full_de_check 0 "plate_full_de"
              ARGS check ${PROJECT_SOURCE_DIR}/examples/plate_impact/plate_full_de.toml)
fdem_cli_test(plate_full_de_run 0 "done: [0-9]+ steps in .*final energy error"
              CLEAN ${FDEM_CLI_OUT}/plate_full_de
              ARGS run ${PROJECT_SOURCE_DIR}/examples/plate_impact/plate_full_de.toml
                   --out ${FDEM_CLI_OUT}/plate_full_de --threads 1)
set_tests_properties(cli.plate_full_de_run PROPERTIES LABELS long TIMEOUT 600)

# --- Nonsense input from the mutation sweep (2,230 mutated inputs): each
# reproducer exits with 2 and one line naming file, key, value and the limit
# it breaks (docs/model-file.md, "Limits"). ---
# A point load or probe further than the largest element size from every
# node (the load was scattered to node -1, the probe read it).
fdem_cli_test(point_load_far 2
              "point_load_far[.]toml:[0-9]+:[0-9]+: loads.1.[.]at = [[]1e[+]308, 0[]]: lies off the mesh: inf mm from the nearest node [(]0, 0[)], more than the limit 1[.]239[0-9]* mm [(]the largest element size of [^ ]*rect[.]geo"
              ARGS check ${D}/point_load_far.toml)
fdem_cli_test(probe_far 2
              "probe_far[.]toml:[0-9]+:[0-9]+: probes.1.[.]at = [[]1e[+]308, 0[]]: lies off the mesh: inf mm from the nearest node"
              ARGS check ${D}/probe_far.toml)
fdem_cli_test(probe_far_run 2 "probe_far[.]toml:[0-9]+:[0-9]+: probes.1.[.]at = .*lies off the mesh"
              CLEAN ${FDEM_CLI_OUT}/probe_far_run
              ARGS run ${D}/probe_far.toml --out ${FDEM_CLI_OUT}/probe_far_run --quiet)
fdem_cli_test(probe_off_mesh 2
              "probe_off_mesh[.]toml:[0-9]+:[0-9]+: probes.1.[.]at = [[]30, 1[]]: lies off the mesh: 20 mm from the nearest node [(]10, 1[)], more than the limit 1[.]239[0-9]* mm"
              ARGS check ${D}/probe_off_mesh.toml)
# Values that overflow what they drive: the limit is printed.
fdem_cli_test(thickness_huge 2
              "thickness_huge[.]toml:[0-9]+:[0-9]+: parts.0.[.]thickness = 1e[+]308: must be at most 1000 times the extent of the mesh [(]10 mm[)], 10000 mm"
              ARGS check ${D}/thickness_huge.toml)
fdem_cli_test(interface_huge_penalty 2
              "interface_huge_penalty[.]toml: the stable time step is 0 s [(]zero, subnormal or not finite[)]: the bond springs add omega.2 = inf 1/s.2 to the elements' own [0-9.e+-]+ s: check the [[][[]interfaces[]][]] penalty"
              ARGS check ${D}/interface_huge_penalty.toml)
fdem_cli_test(interface_subnormal_penalty 2
              "interface_subnormal_penalty[.]toml:[0-9]+:[0-9]+: interfaces.0.[.]penalty = 1e-320: must be a positive normal number [(]at least 2[.]22507e-308[)]"
              ARGS check ${D}/interface_subnormal_penalty.toml)
fdem_cli_test(interface_subnormal_strength 2
              "interface_subnormal_strength[.]toml:[0-9]+:[0-9]+: interfaces.0.[.]normal_strength = 1e-320: must be a positive normal number"
              ARGS check ${D}/interface_subnormal_strength.toml)
fdem_cli_test(interface_snap_back 2
              "interface_snap_back[.]toml:[0-9]+:[0-9]+: interfaces.0.: interface 'lower-upper': GIc = 0[.]969 is below N.2 / [(]2 K[)] = 80.2 / [(]2 . 1000[)] = 3[.]2: the penalty is too soft"
              ARGS check ${D}/interface_snap_back.toml)
fdem_cli_test(friction_huge 2
              "friction_huge[.]toml:[0-9]+:[0-9]+: contact.0.[.]friction = 1e[+]308: must be at most 10"
              ARGS check ${D}/friction_huge.toml)
fdem_cli_test(end_time_too_many_steps 2
              "end_time_too_many_steps[.]toml:[0-9]+:[0-9]+: time[.]end = 1e[+]06 s needs about 1[.]2e[+]13 steps of dt = [0-9.e+-]+ s [(]stable step set by element [0-9]+ of part 'plate'[)], more than the limit 1e[+]09 steps"
              ARGS check ${D}/end_time_too_many_steps.toml)
# A material library that is not TOML (the mesh): the model file and key are named.
fdem_cli_test(material_library_not_toml 2
              "material_library_not_toml[.]toml:[0-9]+:[0-9]+: material_library = 'rect[.]geo': cannot read it: [^ ]*rect[.]geo:1:1: TOML syntax error"
              ARGS check ${D}/material_library_not_toml.toml)
# Found by the fuzzer (tests/fuzz): a duplicated element line made the model
# reader index a part not made yet (SIGSEGV).
fdem_cli_test(duplicate_element 2
              "duplicate_element[.]toml:[0-9]+:[0-9]+: parts.0.[.]group = 'plate': the group lists cell [0-9]+ twice [(]a duplicate element in [^ ]*duplicate_element[.]msh[)]"
              ARGS check ${D}/duplicate_element.toml)
# A fibre angle of 1e308 degrees overflowed on its way to radians (NaN stiffness).
fdem_cli_test(angle_huge 2
              "angle_huge[.]toml:[0-9]+:[0-9]+: parts.0.[.]angle = 1e[+]308: must lie in [[]-360, 360[]]: a fibre angle in degrees"
              ARGS check ${D}/angle_huge.toml)
# Found by a longer sweep (seed 5): a fracture energy of 1e308 (a cohesive
# zone of inf mm in the report), a bond search tolerance of 4294967297 mm
# (every node bonded to every face: the run diverged), a mesh name longer
# than the system allows (a filesystem exception, exit 1).
fdem_cli_test(interface_huge_gic 2
              "interface_huge_gic[.]toml:[0-9]+:[0-9]+: interfaces.0.[.]GIc = 1e[+]308: a fracture energy must lie in [[]1e-06, 1e[+]06[]] N/mm"
              ARGS check ${D}/interface_huge_gic.toml)
fdem_cli_test(interface_huge_eta 2
              "interface_huge_eta[.]toml:[0-9]+:[0-9]+: interfaces.0.[.]eta = 1e[+]308: must lie in [[]0[.]001, 100[]]: a mixed-mode exponent"
              ARGS check ${D}/interface_huge_eta.toml)
fdem_cli_test(interface_huge_tolerance 2
              "interface_huge_tolerance[.]toml:[0-9]+:[0-9]+: interfaces.0.[.]tolerance = 4294967297: must be at most the extent of the mesh [(]10 mm[)]"
              ARGS check ${D}/interface_huge_tolerance.toml)
fdem_cli_test(mesh_name_too_long 2
              "mesh_name_too_long[.]toml:[0-9]+:[0-9]+: mesh = 'x+[.][.][.]: cannot access the mesh file .*: File name too long"
              ARGS check ${D}/mesh_name_too_long.toml)

include(${CMAKE_CURRENT_SOURCE_DIR}/mesh_inputs.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/user_reports.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/plate_symmetry.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/dcb_example.cmake)
