# Test support, linked only by tests and benchmarks: procedural object libraries, an analytic
# RGB-D capture, and bingrasp-make-samples (the generator of samples/).
bingrasp_module(testing
  PUBLIC_LIBS bingrasp_formats bingrasp_reproject)
