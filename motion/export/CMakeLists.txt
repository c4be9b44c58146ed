# mugl_export: writes generated motions as JSON, .npz, BVH, self-contained
# HTML viewers and glTF 2.0 (.gltf, .glb). Builds on mugl_motion and mugl_body
# (the user's SMPL-X body), and mugl_timeline for a timeline's segment
# ranges: no gRPC, no LibTorch.
add_library(mugl_export STATIC
  body_mesh.cc       # the user's SMPL-X body as the glTF export skins it
  bone_mesh.cc       # the tapered-box body the glTF export skins
  bvh_writer.cc      # BVH, one file per person
  euler.cc           # rotation matrices -> Euler angles for BVH
  export_body.cc     # the user's SMPL-X body fitted for the exporters
  export_bundle.cc   # one file, or several as one zip
  export_context.cc  # what the writers need beside the motion
  export_files.cc    # the exported files in memory: names, bytes, types
  export_format.cc   # format names, file extensions, media types
  exporter.cc        # the exported files written into a folder
  file_stem.cc       # file names of a motion's files
  frame_name.cc      # names of the coordinate frames
  gltf_writer.cc     # glTF 2.0 scenes: skins, body meshes, the animation
  html_template.cc   # the self-contained viewer page
  html_writer.cc     # HTML viewer files
  joint_names.cc     # joint names of the exported skeleton
  json_writer.cc     # the JSON layout (docs/formats.md)
  motion_check.cc    # checks of a motion before it is written
  npz_writer.cc      # the .npz layout
  smplx_writer.cc    # SMPL-X body parameters, AMASS's .npz layout
  timeline_files.cc  # a timeline's file stem and its segments file
  yup_motion.cc      # a motion in the y-up, centred frame
)
target_include_directories(mugl_export PUBLIC ${PROJECT_SOURCE_DIR})
mugl_target_warnings(mugl_export)
target_link_libraries(mugl_export PUBLIC mugl_motion mugl_body mugl_timeline
  absl::status absl::statusor absl::strings absl::str_format absl::span
  nlohmann_json::nlohmann_json TinyGLTF::TinyGLTF)
