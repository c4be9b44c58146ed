# mugl_timeline: long scenes composed from action segments (issue 24;
# docs/timelines.md). Plain arrays on mugl_motion, no LibTorch: the plan of
# candidate requests and the composition; model/timeline_generator runs the
# plan in process, the server through its batcher.
add_library(mugl_timeline STATIC
  timeline_spec.cc      # the request, its limits and validation
  timeline_plan.cc      # which candidates to generate, and their seeds
  timeline_geometry.cc  # quaternions, yaw placement, heading
  timeline_blend.cc     # inertialization of a seam
  timeline_track.cc     # one person's composed frames, appending a clip
  timeline_match.cc     # placement onto a track and the matching cost
  timeline_compose.cc   # the whole composition and the output options
  segment_text.cc       # "<class>[:<duration>]" of the command lines
)
target_include_directories(mugl_timeline PUBLIC ${PROJECT_SOURCE_DIR})
mugl_target_warnings(mugl_timeline)
target_link_libraries(mugl_timeline PUBLIC mugl_motion absl::status
                      absl::statusor absl::strings)
# Same bytes whatever flags a build adds (e.g. -march=native): no
# compiler-fused multiply-adds, as in motion/'s kernels.
set_source_files_properties(timeline_geometry.cc timeline_blend.cc
  timeline_track.cc timeline_match.cc timeline_compose.cc PROPERTIES
  COMPILE_OPTIONS "-ffp-contract=off")
