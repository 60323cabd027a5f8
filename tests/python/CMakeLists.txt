# The Python module's tests (pytest, run by CTest, label "py"): the module from the build tree
# (PYTHONPATH), the CLI beside it to compare against, the scenes.
function(shadediff_add_pytest name file)
  add_test(NAME ${name}
    COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/${file})
  set_tests_properties(${name} PROPERTIES LABELS py TIMEOUT 300
    ENVIRONMENT "PYTHONPATH=$<TARGET_FILE_DIR:shadediff_python>;SHADEDIFF_EXE=$<TARGET_FILE:shadediff>;SHADEDIFF_SCENES=${PROJECT_SOURCE_DIR}/scenes;SHADEDIFF_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endfunction()
shadediff_add_pytest(py_module test_module.py)
shadediff_add_pytest(py_examples test_examples.py)
