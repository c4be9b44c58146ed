# mugl_train: training and evaluation, the top dependency level: training
# data (HDF5, Debian's libhdf5-dev), the training step and its losses,
# distillation data sets, MMD evaluation and plots. Builds on mugl_model;
# nothing in serving depends on it (docs/architecture.md, "Folders and the
# dependency rule").
find_package(HDF5 REQUIRED COMPONENTS C)
add_library(mugl_train STATIC
  allocator_tuning.cc   # glibc malloc settings for training processes
  batch_norm_statistics.cc # precise BatchNorm statistics at a run's end
  dataset.cc            # the published HDF5 training layout
  dataset_distill.cc    # data sets generated from a checkpoint
  distributed.cc        # torchrun's environment, the c10d process group
  eval.cc               # MMD evaluation of a checkpoint against data
  eval_plots.cc         # the charts mugl-eval draws
  frame_conv5x5.cc      # the encoder's per-frame 5 x 5 convolutions
  loss.cc               # the training loss
  mmd.cc                # maximum mean discrepancy
  pose_loss.cc          # the loss's pose terms as one autograd node
  rank_agreement.cc     # every rank's options and inputs, compared
  repository_publish.cc # a trained checkpoint as a model repository version
  smplx_dataset.cc      # SMPL-X motion files -> training data (mugl-dataset)
  smplx_manifest.cc     # mugl-dataset's manifest of samples
  smplx_motion_file.cc  # one AMASS-style SMPL-X motion file, read and checked
  stage_timer.cc        # per-stage wall-clock timing of a training step
  svg_plot.cc           # small hand-written SVG charts
  sync_batch_norm.cc    # BatchNorm over the global batch of all ranks
  train_adam.cc         # Adam with L2 weight decay, as torch.optim.Adam
  train_forward.cc      # the training forward pass
  train_kinematics.cc   # forward kinematics with a hand-written backward
  train_options.cc      # training options and their checks
  train_progress.cc     # the progress bar of mugl-train
  train_sampler.cc      # the order an epoch visits the samples
  train_schedule.cc     # learning-rate and KL schedules
  trainer.cc            # the training loop, checkpoints, resume
)
# Data-parallel training: Debian's libtorch_cpu exports c10d's TCPStore and
# ProcessGroupGloo and links Debian's libgloo, whose headers (libgloo-dev)
# ProcessGroupGloo.hpp includes under USE_C10D_GLOO.
find_library(MUGL_GLOO gloo REQUIRED)
set_source_files_properties(distributed.cc PROPERTIES
                            COMPILE_DEFINITIONS USE_C10D_GLOO)
target_include_directories(mugl_train PUBLIC ${PROJECT_SOURCE_DIR}
                           ${HDF5_INCLUDE_DIRS})
mugl_target_warnings(mugl_train)
target_link_libraries(mugl_train PUBLIC mugl_model mugl_body ${HDF5_C_LIBRARIES}
  absl::status absl::statusor absl::strings absl::str_format absl::span
  nlohmann_json::nlohmann_json ${MUGL_GLOO})
# The kinematics' eight-frame kernels take square roots lane by lane; without
# errno to set, GCC turns them into vector square roots. Their 32-byte
# vectors never cross a function boundary (everything is inlined), so GCC's
# note that such arguments changed ABI long ago does not apply.
set_source_files_properties(train_kinematics.cc PROPERTIES COMPILE_OPTIONS
  "-fno-math-errno;$<$<CXX_COMPILER_ID:GNU>:-Wno-psabi>")
