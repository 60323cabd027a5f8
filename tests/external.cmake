# The hand-over to other renderers (docs/external.md), label "pipe": `info --json` on every scene
# against the schema kept in docs/schema/ (Debian's /usr/bin/python3 with python3-jsonschema).
add_test(NAME pipe_scene_info_schema
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/validation/validate_scene_info.py
          --shadediff $<TARGET_FILE:shadediff> --schema ${PROJECT_SOURCE_DIR}/docs/schema/scene-info-v1.schema.json
          --scenes ${PROJECT_SOURCE_DIR}/scenes)
set_tests_properties(pipe_scene_info_schema PROPERTIES LABELS pipe TIMEOUT 120)
