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
