# core/: C11 only; depends on libm and jansson, nothing else (DESIGN.md).
file(GLOB POISE_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
add_library(poise_core STATIC ${POISE_CORE_SOURCES})
target_include_directories(poise_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(poise_core PUBLIC PkgConfig::JANSSON m)
