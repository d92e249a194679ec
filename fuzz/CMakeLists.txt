# Fuzz harnesses fuzz/fuzz_<target>.cpp (libFuzzer's LLVMFuzzerTestOneInput).
# - Normal builds: each becomes bingrasp-fuzz-replay-<target>, which ctest runs over
#   tests/fuzz/seeds/<target> and tests/fuzz/regressions/<target> (inputs a fuzzer once
#   failed on: they stay as regression tests).
# - -DBINGRASP_FUZZ=ON with clang (scripts/fuzz): each becomes bingrasp-fuzz-<target>, a
#   libFuzzer binary with ASan + UBSan; only formats/ and the sources below are built.
set(FUZZ_config_SOURCES ${CMAKE_SOURCE_DIR}/annotate/gripper.cpp
                        ${CMAKE_SOURCE_DIR}/annotate/gripper_geometry.cpp
                        ${CMAKE_SOURCE_DIR}/annotate/gripper_rec.cpp)
set(FUZZ_labelme_SOURCES ${CMAKE_SOURCE_DIR}/reproject/hand_label.cpp
                          ${CMAKE_SOURCE_DIR}/reproject/capture.cpp)
set(FUZZ_TARGETS mesh config labelme scene)

# FuzzedDataProvider.h ships with clang's compiler-rt headers (Debian: libclang-rt-14-dev or
# libclang-common-14-dev); a gcc build finds it there too.
file(GLOB FUZZ_PROVIDER_DIRS /usr/lib/llvm-*/lib/clang/*/include)
find_path(FUZZ_PROVIDER_INCLUDE fuzzer/FuzzedDataProvider.h PATHS ${FUZZ_PROVIDER_DIRS})
if(FUZZ_PROVIDER_INCLUDE AND NOT BINGRASP_FUZZ)
  # Copy the one header: clang's include folder also holds clang's own stddef.h and friends.
  configure_file(${FUZZ_PROVIDER_INCLUDE}/fuzzer/FuzzedDataProvider.h
                 ${CMAKE_BINARY_DIR}/fuzz_include/fuzzer/FuzzedDataProvider.h COPYONLY)
  set(FUZZ_PROVIDER_INCLUDE ${CMAKE_BINARY_DIR}/fuzz_include)
endif()

foreach(target ${FUZZ_TARGETS})
  if(target STREQUAL "scene" AND NOT FUZZ_PROVIDER_INCLUDE)
    message(STATUS "bingrasp: fuzzer/FuzzedDataProvider.h not found (clang's libclang-rt-14-dev): "
                   "no scene fuzz replay")
    continue()
  endif()
  if(BINGRASP_FUZZ)
    set(exe bingrasp-fuzz-${target})
    add_executable(${exe} fuzz_${target}.cpp ${FUZZ_${target}_SOURCES})
    target_link_options(${exe} PRIVATE -fsanitize=fuzzer)
  else()
    set(exe bingrasp-fuzz-replay-${target})
    add_executable(${exe} fuzz_${target}.cpp replay_main.cpp ${FUZZ_${target}_SOURCES})
    set(inputs)
    foreach(kind seeds regressions)
      if(EXISTS ${CMAKE_SOURCE_DIR}/tests/fuzz/${kind}/${target})
        list(APPEND inputs ${CMAKE_SOURCE_DIR}/tests/fuzz/${kind}/${target})
      endif()
    endforeach()
    if(inputs)
      add_test(NAME fuzz_replay_${target} COMMAND ${exe} ${inputs})
    endif()
  endif()
  target_include_directories(${exe} PRIVATE ${OpenCV_INCLUDE_DIRS})
  if(FUZZ_PROVIDER_INCLUDE)
    target_include_directories(${exe} SYSTEM PRIVATE ${FUZZ_PROVIDER_INCLUDE})
  endif()
  target_link_libraries(${exe} PRIVATE bingrasp_formats yaml-cpp nlohmann_json::nlohmann_json
                                       opencv_core opencv_imgproc opencv_imgcodecs)
endforeach()
