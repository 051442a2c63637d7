# tools/: the `poise` command-line program, one file per subcommand.
file(GLOB POISE_TOOL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
add_executable(poise ${POISE_TOOL_SOURCES})
target_link_libraries(poise PRIVATE poise_fit poise_capture poise_core)
if(TARGET poise_synth)
  target_link_libraries(poise PRIVATE poise_synth)
endif()
# A C program linking the static Ceres library needs the C++ linker.
set_target_properties(poise PROPERTIES LINKER_LANGUAGE CXX)
