# The Blender add-on (client/blender/mugl_blender, Python, standard library
# only), zipped by the target mugl_blender_zip into
# ${CMAKE_CURRENT_BINARY_DIR}/mugl_blender.zip for Blender's
# Edit > Preferences > Add-ons > Install (docs/blender.md). Nothing to
# compile; tests/client/blender runs it in a headless Blender.
set(sources
  __init__.py     # bl_info, register(): the settings, operators, panel, menu
  http_api.py     # the HTTP/JSON API over urllib, errors as ApiError
  jobs.py         # a blocking call on a worker thread, polled from the UI
  importer.py     # Import MUGL file: glTF/GLB and BVH with Blender's importers, .npz
  operators.py    # Refresh classes, Generate, Import MUGL file
  panel.py        # the MUGL panel in the 3-D view's sidebar
  properties.py   # scene.mugl and the class-name search
  rig.py          # motions -> keyframed armatures, y-up -> z-up
  smplx_import.py # Import SMPL-X: .npz parameters -> a keyframed armature
)
set(MUGL_BLENDER_ZIP ${CMAKE_CURRENT_BINARY_DIR}/mugl_blender.zip CACHE INTERNAL
    "The add-on's zip (tests/client/blender)")
list(TRANSFORM sources PREPEND mugl_blender/ OUTPUT_VARIABLE members)
list(TRANSFORM members PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/ OUTPUT_VARIABLE inputs)
add_custom_command(OUTPUT ${MUGL_BLENDER_ZIP}
  COMMAND ${CMAKE_COMMAND} -E rm -f ${MUGL_BLENDER_ZIP}
  COMMAND ${CMAKE_COMMAND} -E tar cf ${MUGL_BLENDER_ZIP} --format=zip ${members}
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
  DEPENDS ${inputs}
  COMMENT "Blender add-on mugl_blender.zip"
  VERBATIM)
add_custom_target(mugl_blender_zip ALL DEPENDS ${MUGL_BLENDER_ZIP})
