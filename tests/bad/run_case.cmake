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

# The placeholder @TEXT@ in args becomes `value`; written @~TEXT@ (drop "~") it is removed.
macro(replace_placeholder drop text value)
  if("${drop}" STREQUAL "~")
    string(REPLACE "@~${text}@" "" args "${args}")
  else()
    string(REPLACE "@${text}@" "${value}" args "${args}")
  endif()
endmacro()

# @IN:NAME@: copy the input into the output folder; it must come out unchanged.
set(copied "")
# @~IN:NAME@ (and @~FIFO@, @~TMP@, @~LINK@ below): the same file made, the placeholder dropped from
# the arguments (a file the command finds by itself, beside the one it is given).
while(args MATCHES "@(~?)IN:([^@]+)@")
  set(drop "${CMAKE_MATCH_1}")
  set(name "${CMAKE_MATCH_2}")
  file(COPY_FILE "${BAD}/${name}" "${out}/${name}")
  list(APPEND copied "${name}")
  replace_placeholder("${drop}" "IN:${name}" "${out}/${name}")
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
# Special files, made here (git holds none): @FIFO:NAME@ a named pipe, @SPARSE:NAME@ a 300 MiB
# sparse file (over every text-file limit, no disk used), @TMP:NAME@ tests/bad/files/NAME copied
# beside them, all in the case's generated folder (@HERE@); @LINK:NAME>TARGET@ a symbolic link
# NAME in the output folder pointing at TARGET (an @IN@ copy there), @HARDLINK:NAME>TARGET@ a hard
# link; links must come out unchanged too.
while(args MATCHES "@(~?)(FIFO|SPARSE|TMP):([^@]+)@")
  set(drop "${CMAKE_MATCH_1}")
  set(kind "${CMAKE_MATCH_2}")
  set(name "${CMAKE_MATCH_3}")
  set(special "${gen_here}/${name}")
  get_filename_component(parent "${special}" DIRECTORY)
  file(MAKE_DIRECTORY "${parent}")
  if(kind STREQUAL "FIFO")
    execute_process(COMMAND mkfifo "${special}" RESULT_VARIABLE made)
    if(NOT made EQUAL 0)
      message(FATAL_ERROR "mkfifo ${special} failed")
    endif()
  elseif(kind STREQUAL "SPARSE")
    execute_process(COMMAND truncate -s 300M "${special}")
  else()
    get_filename_component(leaf "${name}" NAME)
    file(COPY_FILE "${BAD}/${leaf}" "${special}")
  endif()
  replace_placeholder("${drop}" "${kind}:${name}" "${special}")
endwhile()
while(args MATCHES "@(~?)(LINK|HARDLINK):([^@>]+)>([^@]+)@")
  set(drop "${CMAKE_MATCH_1}")
  set(kind "${CMAKE_MATCH_2}")
  set(name "${CMAKE_MATCH_3}")
  set(target "${CMAKE_MATCH_4}")
  if(kind STREQUAL "LINK")
    file(CREATE_LINK "${target}" "${out}/${name}" SYMBOLIC)
  else()
    file(CREATE_LINK "${out}/${target}" "${out}/${name}")
  endif()
  list(APPEND copied "${name}")
  replace_placeholder("${drop}" "${kind}:${name}>${target}" "${out}/${name}")
endwhile()
string(REPLACE "@HERE@" "${gen_here}" args "${args}")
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
