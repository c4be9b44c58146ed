# The rule that embeds server/playground/index.html into mugl_server: at build
# time embed_page.cmake writes it into ${MUGL_PLAYGROUND_PAGE_CC} as a char
# array (rebuilt when the page or the script changes). Included by
# server/CMakeLists.txt, which lists ${MUGL_PLAYGROUND_PAGE_CC} in
# mugl_server's sources.
set(MUGL_PLAYGROUND_PAGE_HTML ${CMAKE_CURRENT_LIST_DIR}/index.html)
set(MUGL_PLAYGROUND_PAGE_CC ${CMAKE_CURRENT_BINARY_DIR}/playground_page.cc)
add_custom_command(
  OUTPUT ${MUGL_PLAYGROUND_PAGE_CC}
  COMMAND ${CMAKE_COMMAND} -DINPUT=${MUGL_PLAYGROUND_PAGE_HTML}
          -DOUTPUT=${MUGL_PLAYGROUND_PAGE_CC}
          -P ${CMAKE_CURRENT_LIST_DIR}/embed_page.cmake
  DEPENDS ${MUGL_PLAYGROUND_PAGE_HTML} ${CMAKE_CURRENT_LIST_DIR}/embed_page.cmake
  COMMENT "Embedding the playground page"
  VERBATIM)
