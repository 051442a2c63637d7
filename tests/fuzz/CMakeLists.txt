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
