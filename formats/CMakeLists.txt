bingrasp_module(formats
  PUBLIC_LIBS Eigen3::Eigen Threads::Threads
  PRIVATE_LIBS yaml-cpp assimp::assimp opencv_core opencv_imgproc opencv_imgcodecs CLI11::CLI11
               ${HDF5_C_LIBRARIES} ZLIB::ZLIB libdeflate nlohmann_json::nlohmann_json
               ${QHULL_R_LIBRARY})
target_include_directories(bingrasp_formats PRIVATE ${HDF5_C_INCLUDE_DIRS} ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(bingrasp_formats PRIVATE BINGRASP_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
# Only version.cpp sees the commit: a new commit then recompiles one file, not all of formats/
# (the define is part of every compile command, so ccache would miss on all of them).
set_source_files_properties(version.cpp PROPERTIES COMPILE_DEFINITIONS
  "BINGRASP_VERSION=\"${PROJECT_VERSION}\";BINGRASP_GIT_SHA=\"${BINGRASP_GIT_SHA}\"")
