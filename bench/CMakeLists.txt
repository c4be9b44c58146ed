# Google Benchmark programs (docs/benchmarks.md); bench/serve/ holds the
# service benchmark scripts, which run the built server and load generator.
# The checkpoint every benchmark runs: the published release, or a random
# network of its shape.
add_library(mugl_bench_support STATIC bench_checkpoint.cc)
target_include_directories(mugl_bench_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mugl_bench_support PUBLIC mugl_model)
target_compile_definitions(mugl_bench_support PRIVATE
  MUGL_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared/mugl-official")
mugl_target_warnings(mugl_bench_support)

# generator_bench: motions/s of the generator, plain and fast paths.
add_executable(generator_bench generator_bench.cc)
target_link_libraries(generator_bench PRIVATE mugl_bench_support mugl_model benchmark::benchmark)
# train_bench: training steps/s, the forward pass and its parts.
add_executable(train_bench train_bench.cc)
target_link_libraries(train_bench PRIVATE mugl_train benchmark::benchmark)

# motion_framing_bench: what the HTTP edge spends per motion in each framing.
add_executable(motion_framing_bench motion_framing_bench.cc)
target_link_libraries(motion_framing_bench PRIVATE mugl_bench_support mugl_server
                      benchmark::benchmark)

# export_bench: what each export format costs per motion (render, write).
add_executable(export_bench export_bench.cc)
target_link_libraries(export_bench PRIVATE mugl_bench_support mugl_model mugl_export
                      benchmark::benchmark)
# body_mesh_bench: the glTF/GLB export with and without an SMPL-X body of
# realistic size (a synthetic model, from the tests' support library).
add_executable(body_mesh_bench body_mesh_bench.cc)
target_link_libraries(body_mesh_bench PRIVATE mugl_model mugl_export
                      mugl_body_test_support benchmark::benchmark)

# timeline_bench: timelines per second (issue 24): candidates and composition.
add_executable(timeline_bench timeline_bench.cc)
target_link_libraries(timeline_bench PRIVATE mugl_bench_support mugl_model benchmark::benchmark)
# timeline_quality: seam smoothness of timelines against the model's own
# motions, and the seam plot of docs/timelines.md (train/svg_plot.h).
add_executable(timeline_quality timeline_quality.cc)
target_link_libraries(timeline_quality PRIVATE mugl_bench_support mugl_model mugl_train)

# timeline_mix_bench: timelines and Generate calls through one server.
add_executable(timeline_mix_bench timeline_mix_bench.cc)
target_link_libraries(timeline_mix_bench PRIVATE mugl_server CLI11::CLI11)

foreach(bench generator_bench train_bench motion_framing_bench export_bench
        body_mesh_bench timeline_bench timeline_quality timeline_mix_bench)
  mugl_target_warnings(${bench})
  target_compile_definitions(${bench} PRIVATE
    MUGL_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared/mugl-official")
endforeach()
# train_profile: one training step's time by stage and by backward node.
add_executable(train_profile train_profile.cc)
target_link_libraries(train_profile PRIVATE mugl_train)
# latent_probe: where a trained checkpoint's MMD gap comes from: its training
# data, its decoder on posterior latents, and generation (docs/training.md).
add_executable(latent_probe latent_probe.cc)
target_link_libraries(latent_probe PRIVATE mugl_train CLI11::CLI11)
