# Helpers for the client tests (tests/clients/*.sh, registered by tests/CMakeLists.txt).
# bvh_positions: our reader + writer + FK, printing world joint positions as JSON
# for the three.js and Blender scripts to compare against. The scripts find it
# next to this directory's build output (build/tests/clients/bvh_positions).
add_executable(bvh_positions bvh_positions.c)
target_link_libraries(bvh_positions PRIVATE poise_core)
