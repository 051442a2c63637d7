# Tests. Every tests/unit/test_*.c is one ctest test (label "unit"); each prints
# what it checks and the numbers it measured. Environment given to every test:
#   POISE_DATA        ../shared/data (third-party real data, read-only)
#   POISE_SOURCE_DIR  the project's source tree
#   POISE_BIN         the poise executable
#   POISE_TMP         a scratch directory inside the build tree
set(POISE_TEST_TMP ${CMAKE_BINARY_DIR}/test-tmp)
file(MAKE_DIRECTORY ${POISE_TEST_TMP})
set(POISE_TEST_ENV
    POISE_DATA=${POISE_SHARED_DATA}
    POISE_SOURCE_DIR=${CMAKE_SOURCE_DIR}
    POISE_BIN=$<TARGET_FILE:poise>
    POISE_TMP=${POISE_TEST_TMP})

add_library(poise_testlib STATIC check.c)
target_include_directories(poise_testlib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(poise_testlib PUBLIC poise_core)

file(GLOB POISE_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_*.c)
foreach(src ${POISE_UNIT_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE poise_testlib poise_fit poise_capture poise_core)
  if(TARGET poise_synth)
    target_link_libraries(${name} PRIVATE poise_synth)
  endif()
  set_target_properties(${name} PROPERTIES LINKER_LANGUAGE CXX)
  string(REGEX REPLACE "^test_" "" short ${name})
  add_test(NAME unit.${short} COMMAND ${name})
  set_tests_properties(unit.${short} PROPERTIES LABELS unit ENVIRONMENT "${POISE_TEST_ENV}" TIMEOUT 600)
endforeach()

# Shell-driven tests (CLI behaviour, real third-party clients): tests/cli/*.sh and
# tests/clients/*.sh, each one ctest test.
file(GLOB POISE_SH_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.sh)
foreach(script ${POISE_SH_TESTS})
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME cli.${name} COMMAND bash ${script})
  set_tests_properties(cli.${name} PROPERTIES LABELS cli ENVIRONMENT "${POISE_TEST_ENV}" TIMEOUT 600)
endforeach()
# The whole studio4 capture at 30 frames/s: ~2.5 min of rendering alone on 2 busy cores.
if(TEST cli.fit_studio4)
  set_tests_properties(cli.fit_studio4 PROPERTIES TIMEOUT 1200)
endif()
add_subdirectory(clients) # helper programs for the client tests
file(GLOB POISE_CLIENT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/clients/*.sh)
foreach(script ${POISE_CLIENT_TESTS})
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME clients.${name} COMMAND bash ${script})
  set_tests_properties(clients.${name} PROPERTIES LABELS clients ENVIRONMENT "${POISE_TEST_ENV}" TIMEOUT 900
                       SKIP_RETURN_CODE 77)
endforeach()

if(POISE_FUZZ)
  add_subdirectory(fuzz)
endif()
