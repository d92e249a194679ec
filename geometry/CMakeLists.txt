# Exact scene geometry and ray queries, shared by gen (rendering) and annotate (labels).
# Embree stays private: no Embree type appears in a header.
bingrasp_module(geometry
  PUBLIC_LIBS bingrasp_formats
  PRIVATE_LIBS embree)
