# End-to-end checks of the command-line tools (see tests/cli_test.sh).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh)
  add_test(NAME cli_end_to_end
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE_DIR:bingrasp-inspect>
           WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
endif()

# The Python package (python/) and the exporters' independent readers, with Debian's pytest.
add_test(NAME python_tests
         COMMAND bash ${CMAKE_SOURCE_DIR}/python/run_tests.sh $<TARGET_FILE_DIR:bingrasp-gen>
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(python_tests PROPERTIES TIMEOUT 600)
# Batch runs into shared folders: shards, ranges, resume, locks, merge, split (tests/batch_test.sh).
add_test(NAME batch_runs
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/batch_test.sh $<TARGET_FILE_DIR:bingrasp-gen>
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
