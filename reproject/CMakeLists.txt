# PCL's config adds VTK and Qt to ${PCL_LIBRARIES}; ICP needs only these PCL libraries, and
# their own dependencies come in through the shared libraries themselves.
set(REPROJECT_PCL_LIBS pcl_common pcl_registration pcl_search pcl_kdtree pcl_features
                       pcl_filters pcl_sample_consensus pcl_octree)
bingrasp_module(reproject
  PUBLIC_LIBS bingrasp_formats
  PRIVATE_LIBS ${REPROJECT_PCL_LIBS} nlohmann_json::nlohmann_json opencv_core opencv_imgproc
               opencv_imgcodecs
  TEST_LIBS bingrasp_testing)
target_include_directories(bingrasp_reproject PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(bingrasp_reproject PRIVATE ${PCL_DEFINITIONS})
