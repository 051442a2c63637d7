# Benchmarks: programs that print figures, not tests (not run by ctest).
#   build/bench/bench_solver   median / p99 microseconds per shape solve
add_executable(bench_solver bench_solver.c)
target_link_libraries(bench_solver PRIVATE poise_core)
#   build/bench/bench_fit CLIP.bvh [threads]   frames/s of poise_fit_clip (clip refit)
add_executable(bench_fit bench_fit.c)
target_link_libraries(bench_fit PRIVATE poise_fit poise_core)
set_target_properties(bench_fit PROPERTIES LINKER_LANGUAGE CXX)
#   build/bench/bench_track DIR [threads]   camera-frames/s and recall, full-frame vs ROI
add_executable(bench_track bench_track.c)
target_link_libraries(bench_track PRIVATE poise_capture poise_core)
set_target_properties(bench_track PROPERTIES LINKER_LANGUAGE CXX)
#   build/bench/bench_render [camera-frames] [threads]   renderer camera-frames/s (1280x720, 2x)
add_executable(bench_render bench_render.c)
target_link_libraries(bench_render PRIVATE poise_synth poise_capture poise_core)
set_target_properties(bench_render PROPERTIES LINKER_LANGUAGE CXX)
#   build/bench/bench_restyle CLIP.bvh [threads]   restyle frames/s (posture; reach + gaze)
add_executable(bench_restyle bench_restyle.c)
target_link_libraries(bench_restyle PRIVATE poise_fit poise_core Threads::Threads)
set_target_properties(bench_restyle PROPERTIES LINKER_LANGUAGE CXX)
#   build/bench/bench_synth [SCENE.json] [frames]   poise synth camera-frames/s (render + encode)
add_executable(bench_synth bench_synth.c)
target_link_libraries(bench_synth PRIVATE poise_synth poise_capture poise_core)
set_target_properties(bench_synth PROPERTIES LINKER_LANGUAGE CXX)
#   cmake --build build --target bench   every benchmark above that exists, one table
#   (bench_all.sh: solver us, restyle/fit/track/render frames/s, nproc, load average)
add_custom_target(bench
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/bench_all.sh ${CMAKE_CURRENT_BINARY_DIR}
          $<TARGET_FILE:poise> ${POISE_SHARED_DATA} ${CMAKE_CURRENT_BINARY_DIR}/bench-work
  DEPENDS poise
  USES_TERMINAL
  COMMENT "Running every benchmark")
foreach(b bench_solver bench_restyle bench_fit bench_track bench_render bench_synth)
  if(TARGET ${b})
    add_dependencies(bench ${b})
  endif()
endforeach()
