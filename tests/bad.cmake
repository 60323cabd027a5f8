# The bad-input suite (tests/bad/cases.txt): one CTest test per case, label "bad". Inputs too big
# to commit are generated here into the build folder (@GEN@).
set(bad_dir ${CMAKE_CURRENT_SOURCE_DIR}/bad)
set(bad_gen ${CMAKE_CURRENT_BINARY_DIR}/bad-gen)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${bad_dir}/cases.txt)

# One light more than core::kMaxLights (4096).
set(lights "")
foreach(i RANGE 4095)
  string(APPEND lights "{ \"type\": \"ambient\", \"color\": [0, 0, 0] },\n")
endforeach()
string(APPEND lights "{ \"type\": \"ambient\", \"color\": [0, 0, 0] }")
file(WRITE ${bad_gen}/too_many_lights.json "{ \"lights\": [\n${lights} ] }\n")

# A key of 100,000 characters: the message cuts its JSON pointer as it cuts quoted text.
string(REPEAT "x" 100000 long_key)
file(WRITE ${bad_gen}/long_key.json "{ \"image\": { \"${long_key}\": 1 } }\n")

# A texture file whose header claims 16384 x 16384 texels (4096 MiB as float RGBA) and whose size
# (70,000 bytes) is plausible for it, so that the texture-memory limit, not the decompression-bomb
# rule, refuses it: from the header, before any texel is allocated or read.
string(REPEAT "0" 70000 texels)
file(WRITE ${bad_gen}/huge_header.pgm "P5\n16384 16384\n255\n${texels}")
file(WRITE ${bad_gen}/tex_memory_file.json "{ \"image\": { \"width\": 16, \"height\": 12 },
  \"camera\": { \"eye\": [0, 3, 5], \"target\": [0, 0, 0], \"up\": [0, 1, 0] },
  \"materials\": { \"t\": { \"texture\": { \"file\": \"huge_header.pgm\" } } },
  \"lights\": [ { \"type\": \"ambient\", \"color\": [1, 1, 1] } ],
  \"objects\": [ { \"shape\": \"plane\", \"size\": [2, 2], \"material\": \"t\" } ] }\n")

file(STRINGS ${bad_dir}/cases.txt bad_lines)
foreach(line IN LISTS bad_lines)
  if(line MATCHES "^([a-z0-9_]+) *\\|")
    set(case ${CMAKE_MATCH_1})
    add_test(NAME bad.${case}
      COMMAND ${CMAKE_COMMAND} -DCASE=${case} -DMANIFEST=${bad_dir}/cases.txt -DBAD=${bad_dir}/files
              -DGEN=${bad_gen} -DEXE=$<TARGET_FILE:shadediff> -DWORK=${CMAKE_CURRENT_BINARY_DIR}/bad-work/${case}
              -P ${bad_dir}/run_case.cmake)
    set_tests_properties(bad.${case} PROPERTIES LABELS bad TIMEOUT 120)
  endif()
endforeach()
