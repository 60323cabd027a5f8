# The hand-over to other renderers (docs/external.md), label "pipe": `info --json` on every scene
# against the schema kept in docs/schema/ (Debian's /usr/bin/python3 with python3-jsonschema).
add_test(NAME pipe_scene_info_schema
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/validation/validate_scene_info.py
          --shadediff $<TARGET_FILE:shadediff> --schema ${PROJECT_SOURCE_DIR}/docs/schema/scene-info-v1.schema.json
          --scenes ${PROJECT_SOURCE_DIR}/scenes)
set_tests_properties(pipe_scene_info_schema PROPERTIES LABELS pipe TIMEOUT 120)

# examples/external-renderer (none of our libraries) against `ray` on two scenes.
foreach(scene default spot-on-plane)
  add_test(NAME pipe_external_renderer_${scene}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/validation/external_renderer.sh $<TARGET_FILE:shadediff>
            $<TARGET_FILE:external_renderer> ${PROJECT_SOURCE_DIR}/scenes/${scene}.json
            ${CMAKE_CURRENT_BINARY_DIR}/external-renderer/${scene})
  set_tests_properties(pipe_external_renderer_${scene} PROPERTIES LABELS pipe TIMEOUT 120)
endforeach()
