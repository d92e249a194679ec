# The composition of a scene (physics -> views -> labels -> write): above gen and annotate.
bingrasp_module(pipeline
  PUBLIC_LIBS bingrasp_gen bingrasp_annotate
  PRIVATE_LIBS nlohmann_json::nlohmann_json)
# The pipeline benchmark compares against raw Embree calls (gen/bare_embree.h).
target_link_libraries(bingrasp-bench-pipeline PRIVATE embree)
