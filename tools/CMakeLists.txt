# Command-line tools: thin mains over the libraries.
add_executable(mugl-import mugl_import_main.cc)
target_link_libraries(mugl-import PRIVATE mugl_model CLI11::CLI11)

if(TARGET mugl_export AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/mugl_sample_main.cc)
  add_executable(mugl-sample mugl_sample_main.cc)
  target_link_libraries(mugl-sample PRIVATE mugl_model mugl_training mugl_export
                        CLI11::CLI11)
endif()

# Training and evaluation (docs/training.md).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/mugl_train_main.cc)
  add_executable(mugl-train mugl_train_main.cc)
  target_link_libraries(mugl-train PRIVATE mugl_training CLI11::CLI11)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/mugl_eval_main.cc)
  add_executable(mugl-eval mugl_eval_main.cc)
  target_link_libraries(mugl-eval PRIVATE mugl_training CLI11::CLI11)
endif()
