# Exporters to other formats (BOP, COCO, grasp rectangles, SMD crops, dataset card) and
# bingrasp-export. Depends on formats only (file I/O); see exporter.h for adding one.
bingrasp_module(export
  PUBLIC_LIBS bingrasp_formats
  PRIVATE_LIBS nlohmann_json::nlohmann_json)
