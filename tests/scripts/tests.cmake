# The node table scripts that print the tables of docs/results.md and docs/rotations.md, on
# small committed results directories (tests/scripts/fixtures/README.md says what they hold),
# against the tables the former Python scripts printed from the same files.
add_test(NAME scripts.results_table
  COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/table_test.sh ${PROJECT_SOURCE_DIR}/scripts/results_tables.mjs
          ${CMAKE_CURRENT_LIST_DIR}/fixtures/results ${CMAKE_CURRENT_LIST_DIR}/fixtures/results.expected.md)
add_test(NAME scripts.rotation_table
  COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/table_test.sh ${PROJECT_SOURCE_DIR}/scripts/rotation_table.mjs
          ${CMAKE_CURRENT_LIST_DIR}/fixtures/rotation ${CMAKE_CURRENT_LIST_DIR}/fixtures/rotation.expected.md)
set_tests_properties(scripts.results_table scripts.rotation_table PROPERTIES SKIP_RETURN_CODE 77)
