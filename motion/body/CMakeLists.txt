# mugl_body: the user's SMPL-X body model (read, checked) and the body shape
# fitted to a checkpoint's skeleton (betas, the shaped mesh, its skinning on
# the 24 joints). Builds on mugl_motion alone (motion/body/ may use motion/
# only; tests/layout/dependency_rule_test.sh checks it); the exporters
# (mugl_export) use it.
add_library(mugl_body STATIC
  body_model.cc  # SMPLX_<GENDER>.npz read and checked
  body_shape.cc  # betas fitted to a skeleton, folded weights, skinning
  shape_joints.cc  # J(betas) for given betas (mugl-dataset)
)
target_include_directories(mugl_body PUBLIC ${PROJECT_SOURCE_DIR})
mugl_target_warnings(mugl_body)
target_link_libraries(mugl_body PUBLIC mugl_motion
  absl::status absl::statusor absl::strings absl::flat_hash_map)
