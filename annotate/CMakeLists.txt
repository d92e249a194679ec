bingrasp_module(annotate
  PUBLIC_LIBS bingrasp_geometry)
