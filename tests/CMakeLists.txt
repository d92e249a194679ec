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
# Batch runs into shared folders: shards, ranges, resume, locks, merge, split (tests/batch_test.sh).
add_test(NAME batch_runs
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/batch_test.sh $<TARGET_FILE_DIR:bingrasp-gen>
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
# kill -9 at random moments, then --resume (tests/kill_resume_test.sh).
add_test(NAME kill_resume
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/kill_resume_test.sh $<TARGET_FILE_DIR:bingrasp-gen>
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
# A one-node Slurm cluster: job array, scancel, resubmit, merge (tests/slurm_test.sh).
add_test(NAME slurm_array
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_test.sh $<TARGET_FILE_DIR:bingrasp-gen>
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(slurm_array PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
# Suction refinement (refine_step 2) gives the labels of exact evaluation (tests/refine_test.sh).
add_test(NAME refine_exact
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/refine_test.sh $<TARGET_FILE_DIR:bingrasp-gen>
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
