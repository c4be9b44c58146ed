file(GLOB MUGL_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cc)
foreach(src ${MUGL_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE mugl_model benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE
    MUGL_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared/mugl-official")
endforeach()
