# The user documentation (README.md, docs/): the scene-key table of docs/scenes.md is the
# binary's own `chute dem keys --markdown`, and every relative link and #anchor resolves.
# Python is Debian's /usr/bin/python3 (standard library only).
add_test(NAME "docs: scene key table"
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/scripts/docs_scene_keys.py
                 $<TARGET_FILE:chute> ${CMAKE_SOURCE_DIR}/docs/scenes.md)
add_test(NAME "docs: links and anchors"
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/scripts/docs_links.py
                 ${CMAKE_SOURCE_DIR})
add_test(NAME "docs: link checker self-test"
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/scripts/docs_links.py --self-test)
set_tests_properties("docs: scene key table" "docs: links and anchors"
                     "docs: link checker self-test" PROPERTIES LABELS "docs")
# Regenerates the table after a change to the scene keys (dem/src/scene.cpp).
add_custom_target(docs_scene_keys
                  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/scripts/docs_scene_keys.py
                          $<TARGET_FILE:chute> ${CMAKE_SOURCE_DIR}/docs/scenes.md --write
                  DEPENDS chute COMMENT "docs/scenes.md: scene key table" VERBATIM)
