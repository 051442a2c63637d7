# Helpers for the client tests (tests/clients/*.sh, registered by tests/CMakeLists.txt).
# bvh_positions: our reader + writer + FK, printing world joint positions as JSON
# for the three.js and Blender scripts to compare against. The scripts find it
# next to this directory's build output (build/tests/clients/bvh_positions).
add_executable(bvh_positions bvh_positions.c)
target_link_libraries(bvh_positions PRIVATE poise_core)

# canonical_rig: a canonical-rig BVH (data-synthetic's layout of the 48-DOF body)
# with every DOF moving, so the clients also read our own rig.
if(TARGET poise_synth)
  add_executable(canonical_rig canonical_rig.c)
  target_link_libraries(canonical_rig PRIVATE poise_synth poise_capture poise_core)
  set_target_properties(canonical_rig PROPERTIES LINKER_LANGUAGE CXX)
endif()
