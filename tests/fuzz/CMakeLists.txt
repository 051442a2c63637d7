# libFuzzer harness for the BVH reader (tests/CMakeLists.txt adds this folder when
# -DPOISE_FUZZ=ON). Needs clang:
#   CC=clang CXX=clang++ cmake -S . -B build-fuzz -DPOISE_FUZZ=ON
#   cmake --build build-fuzz --target fuzz_bvh fuzz_bvh_seeds
#   build-fuzz/tests/fuzz/fuzz_bvh -max_total_time=300 -jobs=1 \
#       -dict=tests/fuzz/bvh.dict build-fuzz/tests/fuzz/corpus build-fuzz/tests/fuzz/seeds
# Seeds: every BVH under POISE_SHARED_DATA cut to its hierarchy and a few frames,
# plus the malformed corpus. A crash the fuzzer finds becomes a regression file
# tests/bvh-malformed/fuzz-*.bvh listed in its MANIFEST.
if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "POISE_FUZZ needs clang: configure with CC=clang CXX=clang++")
endif()

set(POISE_CORE_DIR ${CMAKE_SOURCE_DIR}/core)
# The reader's sources are compiled here with coverage instrumentation rather than
# linking poise_core (built without it).
add_executable(fuzz_bvh fuzz_bvh.c
  ${POISE_CORE_DIR}/bvh_read.c ${POISE_CORE_DIR}/bvh_lex.c ${POISE_CORE_DIR}/bvh_write.c
  ${POISE_CORE_DIR}/clip.c ${POISE_CORE_DIR}/units.c ${POISE_CORE_DIR}/error.c
  ${POISE_CORE_DIR}/atomic_file.c)
target_include_directories(fuzz_bvh PRIVATE ${POISE_CORE_DIR})
target_compile_options(fuzz_bvh PRIVATE -g -O1 -fsanitize=fuzzer,address,undefined
                       -fno-sanitize-recover=undefined)
target_link_options(fuzz_bvh PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(fuzz_bvh PRIVATE m)

add_custom_target(fuzz_bvh_seeds
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/make_seeds.sh ${POISE_SHARED_DATA}
          ${CMAKE_SOURCE_DIR}/tests/bvh-malformed ${CMAKE_CURRENT_BINARY_DIR}/seeds
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/corpus
  COMMENT "BVH fuzz seeds from ${POISE_SHARED_DATA} and the malformed corpus")

# ---- JSON configuration and canonical-clip parsers ----
# One instrumented static library of the core, the camera/rig half of capture and
# the synthetic-data sources (no OpenCV, apriltag or Ceres): each harness links
# only the objects it needs.
file(GLOB POISE_FUZZ_CORE_C CONFIGURE_DEPENDS ${POISE_CORE_DIR}/*.c)
file(GLOB POISE_FUZZ_SYNTH_C CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/data-synthetic/*.c)
add_library(poise_fuzz_lib STATIC ${POISE_FUZZ_CORE_C} ${POISE_FUZZ_SYNTH_C}
            ${CMAKE_SOURCE_DIR}/capture/rig.c ${CMAKE_SOURCE_DIR}/capture/camera.c)
target_include_directories(poise_fuzz_lib PUBLIC ${POISE_CORE_DIR} ${CMAKE_SOURCE_DIR}/capture
                           ${CMAKE_SOURCE_DIR}/data-synthetic)
target_compile_options(poise_fuzz_lib PRIVATE -g -O1 -fsanitize=fuzzer-no-link,address,undefined
                       -fno-sanitize-recover=undefined)
target_link_libraries(poise_fuzz_lib PUBLIC PkgConfig::JANSSON m)

# Harness name -> the folder of hand-made seeds and regressions it reads
# (tests/fuzz/regressions/<name>/); make_json_seeds.sh adds the real files.
set(POISE_JSON_FUZZERS rig layout scene shape_set shape_params rigmap canonical_bvh edit)
foreach(name ${POISE_JSON_FUZZERS})
  add_executable(fuzz_${name} fuzz_${name}.c)
  target_compile_options(fuzz_${name} PRIVATE -g -O1 -fsanitize=fuzzer,address,undefined
                         -fno-sanitize-recover=undefined)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_${name} PRIVATE poise_fuzz_lib)
endforeach()

add_custom_target(fuzz_json_seeds
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/make_json_seeds.sh ${CMAKE_SOURCE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/seeds-json
  COMMENT "Seeds for the JSON and canonical-BVH fuzzers from the source tree")

# ---- capture: track CSV and board JSON readers ----
# tracks.c and board.c (+ tags.c for the family tables, image.c for freeing the
# page image; apriltag is linked uninstrumented) compiled here with coverage.
# Seeds: tests/fuzz/regressions/<name>/ plus the tree's boards
# (make_capture_seeds.sh).
add_executable(fuzz_tracks fuzz_tracks.c ${CMAKE_SOURCE_DIR}/capture/tracks.c)
add_executable(fuzz_board fuzz_board.c ${CMAKE_SOURCE_DIR}/capture/board.c
               ${CMAKE_SOURCE_DIR}/capture/tags.c ${CMAKE_SOURCE_DIR}/capture/image.c)
target_link_libraries(fuzz_board PRIVATE apriltag::apriltag apriltag::apriltag-utils)
foreach(name tracks board)
  target_compile_options(fuzz_${name} PRIVATE -g -O1 -fsanitize=fuzzer,address,undefined
                         -fno-sanitize-recover=undefined)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_${name} PRIVATE poise_fuzz_lib)
endforeach()
add_custom_target(fuzz_capture_seeds
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/make_capture_seeds.sh ${CMAKE_SOURCE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/seeds-capture
  COMMENT "Seeds for fuzz_tracks and fuzz_board from the source tree")
