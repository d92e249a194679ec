bingrasp_module(gen
  PUBLIC_LIBS bingrasp_geometry
  PRIVATE_LIBS ${BULLET_LIBRARIES} ${BULLET_HACD_LIBRARY}
  TEST_LIBS bingrasp_testing)
target_include_directories(bingrasp_gen PRIVATE ${BULLET_INCLUDE_DIRS} /usr/include/bullet/HACD)
# The render benchmark compares against raw Embree calls.
target_link_libraries(bingrasp-bench-render PRIVATE embree)
