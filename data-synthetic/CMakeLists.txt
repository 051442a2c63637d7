# data-synthetic/: scenes, the software renderer and the sequence generator (C11).
file(GLOB POISE_SYNTH_C CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
if(POISE_SYNTH_C)
  add_library(poise_synth STATIC ${POISE_SYNTH_C})
  target_include_directories(poise_synth PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(poise_synth PUBLIC poise_capture poise_core)
endif()
