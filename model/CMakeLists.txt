# mugl_model: the LibTorch level, no gRPC, no HDF5: the network (modules
# named as in the published weights), the fast decoder, the generator, the
# native checkpoint and the readers of PyTorch's files, the importer.
# Builds on mugl_motion (docs/architecture.md, "Folders and the dependency
# rule").
add_library(mugl_model STATIC
  checkpoint.cc         # native checkpoint: manifest, tensor table, trailer
  counter_rng.cc        # counter-based random numbers keyed by (seed, index)
  fast_decoder.cc       # folded BatchNorm, products over micro-batches
  fast_math.cc          # the fast path's element-wise kernels
  fast_normal.cc        # Box-Muller normals, the same bytes on every CPU
  fast_matmul.cc        # batch-invariant matrix product (fixed order)
  fast_rotation.cc      # 6-D to matrix, 8 joints a step, motion/'s bytes
  generator.cc          # latents -> decode -> kinematics -> Motion
  importer.cc           # published model_199.pt -> native checkpoint
  kinematics_torch.cc   # differentiable forward kinematics (training)
  mugl_net.cc           # the network as LibTorch modules (plain path)
  pickle_reader.cc      # a safe pickle VM for torch.save files
  random_checkpoint.cc  # small random checkpoints (tests, tools)
  rotation_torch.cc     # differentiable 6-D rotations (training)
  timeline_generator.cc # timelines in process: plan, generate, compose
  torch_file_reader.cc  # PyTorch legacy and zip torch.save state dicts
  worker_pool.cc        # the generator's threads
)
target_include_directories(mugl_model PUBLIC ${PROJECT_SOURCE_DIR})
mugl_target_warnings(mugl_model)
# OpenBLAS is the BLAS LibTorch loads (via the Debian alternative), which the
# plain path's products run in; mugl_model links it for
# openblas_set_num_threads (generator.cc). The fast path calls no BLAS: its
# products are the project's own fixed-order MatMul (fast_matmul.cc).
target_link_libraries(mugl_model PUBLIC mugl_motion mugl_timeline ${TORCH_LIBRARIES}
  absl::status absl::statusor absl::strings absl::str_format absl::span
  absl::synchronization Threads::Threads ${MUGL_OPENBLAS})

# The fast path's kernels carry their own vector code paths (fast_math,
# fast_matmul: AVX-512F and AVX2 + FMA; fast_normal: AVX-512F and AVX2;
# fast_rotation: AVX2), compiled with target attributes (MUGL_TARGET_*) and
# chosen at run time by CPU features (model/cpu_features.h), so the build
# stays portable (no -mavx2, no -march=native) and still uses the widest
# vectors the machine has. -ffp-contract=off: every kernel performs each
# element's operations exactly as written (no compiler-fused multiply-adds),
# which is what makes the scalar, AVX2 and AVX-512 paths give the same bytes.
set_source_files_properties(fast_decoder.cc fast_math.cc fast_matmul.cc
  fast_normal.cc fast_rotation.cc PROPERTIES COMPILE_OPTIONS
  "-O3;-fno-math-errno;-fno-trapping-math;-ffp-contract=off")
