# Speed of the spin camera's logo pipeline (Google Benchmark): the image processing logo method
# per crop, both variants, and the ball cropper per frame, each with a baseline in the same run.
# Needs the rendered logo set (Embree). See docs/spin.md.
if(TARGET topspin_logo_dataset_lib)
  topspin_add_benchmark(logo_bench
    SOURCES logo_bench.cpp
    LIBRARIES topspin_logo_dataset_lib topspin_render_lib)
endif()
