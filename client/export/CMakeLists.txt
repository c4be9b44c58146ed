# mugl_export: writes generated motions as JSON, .npz, BVH and self-contained
# HTML viewers. Needs only the model's plain components (kinematics, manifest,
# .npy writer): no gRPC, no generator.
file(GLOB MUGL_EXPORT_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(FILTER MUGL_EXPORT_SOURCES EXCLUDE REGEX "_(test|main)\\.cc$")
add_library(mugl_export STATIC ${MUGL_EXPORT_SOURCES})
target_include_directories(mugl_export PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(mugl_export PRIVATE -Wall -Wextra -Wno-unused-parameter)
target_link_libraries(mugl_export PUBLIC
  mugl_geometry mugl_manifest mugl_npy
  absl::status absl::statusor absl::strings absl::str_format absl::span
  nlohmann_json::nlohmann_json)
