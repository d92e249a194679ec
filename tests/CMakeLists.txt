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
# Faults and damaged inputs through the tools (tests/reliability_test.sh, issue 16).
add_test(NAME reliability_end_to_end
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/reliability_test.sh $<TARGET_FILE_DIR:bingrasp-inspect>
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
