# mugl_motion: motion value types and formats with no LibTorch, gRPC or HDF5
# (the bottom dependency level; docs/architecture.md, "Folders and the
# dependency rule").
# Clients, exporters, the server and the model all build on it, so the
# programs that link only this (mugl-client, mugl-loadgen) never load
# LibTorch; tests/layout/dependency_rule_test.sh checks that.
add_library(mugl_motion STATIC
  class_lookup.cc   # classes by id or case-insensitive name
  file_io.cc        # whole-file reads, atomic file writes
  frame.cc          # camera <-> y-up person-centred frames
  http_status_codes.cc  # HTTP statuses <-> canonical status codes
  kinematics.cc     # skeleton, forward kinematics on plain arrays
  manifest.cc       # the native checkpoint's JSON manifest
  model_repository_layout.cc  # DIR/<model>/<version>/, labels, atomic adds
  npy.cc            # numpy .npy read/write, .npz archives of them
  npz_reader.cc     # numpy .npz archives read (stored or deflated)
  regular_file.cc   # opening operator-given files safely
  rotation.cc       # 6-D <-> matrix <-> quaternion, slerp
  sha256.cc         # SHA-256 of buffers and files (OpenSSL)
  token_file.cc     # bearer tokens read from files (server and client)
  upsample.cc       # 4x temporal upsampling
  zip_archive.cc    # uncompressed zip archives in memory
)
target_include_directories(mugl_motion PUBLIC ${PROJECT_SOURCE_DIR})
mugl_target_warnings(mugl_motion)
target_link_libraries(mugl_motion PUBLIC
  absl::status absl::statusor absl::strings absl::span absl::flat_hash_map
  absl::flat_hash_set nlohmann_json::nlohmann_json OpenSSL::Crypto)
# Raw deflate for .npz members (npz_reader.cc); no header of ours exposes it.
find_package(ZLIB REQUIRED)
target_link_libraries(mugl_motion PRIVATE ZLIB::ZLIB)
# The model's vector kernels (model/fast_rotation.cc) promise these files'
# bytes, operation for operation: no compiler-fused multiply-adds here either,
# whatever flags a build adds (e.g. -march=native).
set_source_files_properties(kinematics.cc rotation.cc PROPERTIES
  COMPILE_OPTIONS "-ffp-contract=off")

# body/: mugl_body, the SMPL-X body model and the fitted body shape; it builds
# on mugl_motion alone, and mugl_export uses it.
add_subdirectory(body)

# export/: mugl_export, the file exporters (JSON, NPY, BVH, HTML, glTF) shared by
# mugl-client, mugl-sample and the server; it builds on mugl_motion and mugl_body.
add_subdirectory(export)

# timeline/: mugl_timeline, timelines of action segments (plan and
# composition); it builds on mugl_motion alone.
add_subdirectory(timeline)
