# Mesh files that crash, hang or run commands in gmsh (included from
# CMakeLists.txt, which defines fdem_cli_test and D). Each must end in a
# clean one-line error (exit code 2), not a crash, a hang or a command run.
# Data: tests/data/cli/mesh/ (how each file was made is in its .toml).

set(M ${D}/mesh)

# The bases of the broken files read as they are.
fdem_cli_test(mesh_square_ok 0 "mesh .*square[.]msh: 4 nodes, 2 triangles"
              ARGS check ${M}/square.toml)
fdem_cli_test(mesh_binary_ok 0 "mesh .*rect_binary[.]msh: 36 nodes, 46 triangles"
              ARGS check ${M}/rect_binary.toml)

# gmsh 4.8 corrupts its heap, or dies of SIGSEGV printing nothing: the child
# process that reads the mesh crashes, fdem reports it.
set(crash "gmsh crashed while reading the mesh [(]signal")
set(corrupt "[)]: the file is corrupt or not a mesh gmsh can read$")
fdem_cli_test(mesh_nodes_count_small 2 "nodes_count_small[.]msh: ${crash} SIGABRT${corrupt}"
              ARGS check ${M}/nodes_count_small.toml)
fdem_cli_test(mesh_elements_count_small 2
              "elements_count_small[.]msh: ${crash} SIGABRT${corrupt}"
              ARGS check ${M}/elements_count_small.toml)
fdem_cli_test(mesh_node_tag_max 2 "node_tag_max[.]msh: ${crash} SIGSEGV${corrupt}"
              ARGS check ${M}/node_tag_max.toml)
fdem_cli_test(mesh_flipped_binary 2 "flipped_binary[.]msh: ${crash} SIGSEGV${corrupt}"
              ARGS check ${M}/flipped_binary.toml)

# A .msh that is a script (gmsh would run it as a .geo).
fdem_cli_test(mesh_msh_is_a_script 2
              "script[.]msh: not a gmsh mesh: the first line is not [$]MeshFormat"
              ARGS check ${M}/script_msh.toml)

# A .geo that loops for ever stops at the model's time limit of 2 s.
fdem_cli_test(mesh_endless_loop 2
              "endless_loop[.]geo: meshing the geometry took longer than the limit of 2 s [(]meshing[.]time_limit[)]"
              ARGS check ${M}/endless_loop.toml)
set_tests_properties(cli.mesh_endless_loop PROPERTIES TIMEOUT 30)

# [meshing] keys are checked like the others.
fdem_cli_test(mesh_bad_time_limit 2
              "bad_time_limit[.]toml:17:[0-9]+: meshing[.]time_limit = 0: must be positive"
              ARGS check ${M}/bad_time_limit.toml)
fdem_cli_test(mesh_unknown_key 2 "meshing_unknown_key[.]toml:17:[0-9]+: unknown key 'meshing[.]allow_command'"
              ARGS check ${M}/meshing_unknown_key.toml)

# Shell commands of a .geo: refused by the scan (with file and line), blocked
# when the scan cannot see them (a name built from strings), run only when
# the model allows it. Each runs in a folder of its own and checks whether
# the command's file appeared there.
function(fdem_mesh_command_test name code regex marker expected)
  set(cmd "$<TARGET_FILE:fdem_cli>;check;${M}/${name}.toml")
  add_test(NAME cli.mesh_${name}
           COMMAND ${CMAKE_COMMAND} "-DCMD=${cmd}" "-DEXPECT_CODE=${code}" "-DREGEX=${regex}"
                   "-DMARKER_DIR=${CMAKE_CURRENT_BINARY_DIR}/mesh_commands/${name}"
                   "-DMARKER=${marker}" "-DMARKER_EXPECTED=${expected}"
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_marker.cmake)
  set_tests_properties(cli.mesh_${name} PROPERTIES LABELS cli TIMEOUT 60)
endfunction()
fdem_mesh_command_test(system 2
  "system[.]geo:18: 'System' runs a shell command. meshing a [.]geo does not run commands or write files unless the model allows it [(]meshing[.]allow_commands = true[)]$"
  mesh_marker_system OFF)
fdem_mesh_command_test(hidden_system 2
  "hidden_system[.]geo: gmsh cannot read the file: .*system call [(]gmsh cannot start programs unless the model allows it: meshing[.]allow_commands = true[)]$"
  mesh_marker_hidden OFF)
fdem_mesh_command_test(allowed_system 0 "mesh .*allowed_system[.]geo: [0-9]+ nodes"
  mesh_marker_allowed ON)

# A .geo whose mesh needs more memory than the model's limit of 5 MiB (the
# memory gmsh may allocate): a clean error, not a machine out of memory.
fdem_cli_test(mesh_memory_limit 2
              "large_mesh[.]geo: gmsh ran out of memory while meshing the geometry [(]the limit is 5 MiB, meshing[.]memory_limit[)]$"
              ARGS check ${M}/memory_limit.toml)

# A .geo that calls Exit ends gmsh's process, not fdem.
fdem_cli_test(mesh_exit 2
              "exit[.]geo: gmsh ended while meshing the geometry without a result [(]exit status 0[)]: the script calls Exit"
              ARGS check ${M}/exit.toml)

# Under an address-space limit set by whoever starts fdem (ulimit -v, a test
# harness) lower than the reader's own, the reader keeps the lower one.
add_test(NAME cli.mesh_under_ulimit
         COMMAND ${CMAKE_COMMAND}
                 "-DCMD=/bin/sh;-c;ulimit -v 8000000 && exec \"$<TARGET_FILE:fdem_cli>\" check ${M}/square_ulimit.toml"
                 "-DEXPECT_CODE=0" "-DREGEX=mesh .*square[.]msh: 4 nodes, 2 triangles"
                 -P ${FDEM_CLI_SCRIPT}
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(cli.mesh_under_ulimit PROPERTIES LABELS cli TIMEOUT 60)
