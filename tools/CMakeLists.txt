# Command-line tools: thin mains over the libraries.
add_executable(mugl-import mugl_import_main.cc)
target_link_libraries(mugl-import PRIVATE mugl_model CLI11::CLI11)

# mugl-sample reads data sets (train/) to distil them and writes motions with
# the exporters of motion/export/ (as mugl-client does).
add_executable(mugl-sample mugl_sample_main.cc)
target_link_libraries(mugl-sample PRIVATE mugl_model mugl_train mugl_export
                      CLI11::CLI11)

# Training and evaluation (docs/training.md).
add_executable(mugl-train mugl_train_main.cc)
target_link_libraries(mugl-train PRIVATE mugl_train CLI11::CLI11)
add_executable(mugl-eval mugl_eval_main.cc)
target_link_libraries(mugl-eval PRIVATE mugl_train CLI11::CLI11)

# SMPL-X motion files (AMASS) -> training data (docs/training.md).
add_executable(mugl-dataset mugl_dataset_main.cc)
target_link_libraries(mugl-dataset PRIVATE mugl_train CLI11::CLI11)

foreach(tool mugl-import mugl-sample mugl-train mugl-eval mugl-dataset)
  mugl_target_warnings(${tool})
endforeach()
