# Runs one case of tests/bad/cases.txt: cmake -DCASE=name -DMANIFEST=... -DBAD=... -DGEN=...
#   -DEXE=shadediff -DWORK=folder -P run_case.cmake
# Checks the exit code, that stderr is exactly one line containing the fragment, and that the
# case's output folder holds afterwards exactly what it held before (its copied inputs, unchanged).
cmake_minimum_required(VERSION 3.25)

file(STRINGS "${MANIFEST}" lines)
set(found "")
foreach(line IN LISTS lines)
  if(line MATCHES "^${CASE} *\\|")
    set(found "${line}")
  endif()
endforeach()
if(found STREQUAL "")
  message(FATAL_ERROR "case '${CASE}' not found in ${MANIFEST}")
endif()
# name | exit | fragment | arguments (the arguments may be empty)
string(REGEX MATCH "^[^|]*\\|([^|]*)\\|([^|]*)\\|(.*)$" _ "${found}")
string(STRIP "${CMAKE_MATCH_1}" want_exit)
string(STRIP "${CMAKE_MATCH_2}" fragment)
string(STRIP "${CMAKE_MATCH_3}" args)

file(REMOVE_RECURSE "${WORK}")
set(out "${WORK}/out")
set(gen_here "${WORK}/gen")
file(MAKE_DIRECTORY "${out}" "${gen_here}")

# @IN:NAME@: copy the input into the output folder; it must come out unchanged.
set(copied "")
while(args MATCHES "@IN:([^@]+)@")
  set(name "${CMAKE_MATCH_1}")
  file(COPY_FILE "${BAD}/${name}" "${out}/${name}")
  list(APPEND copied "${name}")
  string(REPLACE "@IN:${name}@" "${out}/${name}" args "${args}")
endwhile()
# @MESH:NAME@: a valid scene around one mesh file, so the OBJ/MTL error is the only one.
while(args MATCHES "@MESH:([^@]+)@")
  set(name "${CMAKE_MATCH_1}")
  set(scene "${gen_here}/scene_${name}.json")
  file(WRITE "${scene}" "{ \"image\": { \"width\": 8, \"height\": 8 },
  \"camera\": { \"eye\": [0, 0, 5], \"target\": [0, 0, 0], \"up\": [0, 1, 0] },
  \"lights\": [ { \"type\": \"ambient\", \"color\": [1, 1, 1] } ],
  \"objects\": [ { \"shape\": \"mesh\", \"file\": \"${BAD}/${name}\" } ] }\n")
  string(REPLACE "@MESH:${name}@" "${scene}" args "${args}")
endwhile()
string(REPLACE "@BAD@" "${BAD}" args "${args}")
string(REPLACE "@GEN@" "${GEN}" args "${args}")
string(REPLACE "@OUT@" "${out}" args "${args}")
separate_arguments(argv UNIX_COMMAND "${args}")

set(hashes "")
foreach(name IN LISTS copied)
  file(SHA256 "${out}/${name}" h)
  list(APPEND hashes "${h}")
endforeach()

execute_process(COMMAND "${EXE}" ${argv}
  WORKING_DIRECTORY "${WORK}"
  RESULT_VARIABLE rc OUTPUT_VARIABLE stdout ERROR_VARIABLE stderr
  TIMEOUT 60)

set(problems "")
if(NOT rc STREQUAL want_exit)
  list(APPEND problems "exit code '${rc}', want ${want_exit}")
endif()
string(REGEX MATCHALL "\n" newlines "${stderr}")
list(LENGTH newlines n_newlines)
if(NOT n_newlines EQUAL 1 OR NOT stderr MATCHES "\n$")
  list(APPEND problems "stderr is not exactly one line (${n_newlines} line breaks)")
endif()
string(FIND "${stderr}" "${fragment}" at)
if(at EQUAL -1)
  list(APPEND problems "stderr does not contain '${fragment}'")
endif()
if(NOT stderr MATCHES "^shadediff: error: ")
  list(APPEND problems "stderr does not start with 'shadediff: error: '")
endif()

# The output folder: only the copied inputs, unchanged; nothing new, no temporary file left.
file(GLOB_RECURSE left RELATIVE "${out}" LIST_DIRECTORIES true "${out}/*")
foreach(f IN LISTS left)
  list(FIND copied "${f}" idx)
  if(idx EQUAL -1)
    list(APPEND problems "left '${f}' in the output folder")
  endif()
endforeach()
foreach(name h IN ZIP_LISTS copied hashes)
  if(NOT EXISTS "${out}/${name}")
    list(APPEND problems "input '${name}' was removed")
  else()
    file(SHA256 "${out}/${name}" now)
    if(NOT now STREQUAL h)
      list(APPEND problems "input '${name}' was changed")
    endif()
  endif()
endforeach()

if(problems)
  list(JOIN problems "\n  " text)
  message(FATAL_ERROR "bad-input case ${CASE}: shadediff ${args}\n  ${text}\nstderr was:\n${stderr}")
endif()
file(REMOVE_RECURSE "${WORK}")
