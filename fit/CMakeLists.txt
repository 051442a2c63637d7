# fit/: C11 plus one C++ bridge to Ceres (*_ceres.cc) behind a C header.
file(GLOB POISE_FIT_C CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
file(GLOB POISE_FIT_CERES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_ceres.cc)
add_library(poise_fit STATIC ${POISE_FIT_C} ${POISE_FIT_CERES})
set_target_properties(poise_fit PROPERTIES LINKER_LANGUAGE CXX)
target_include_directories(poise_fit PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(poise_fit PUBLIC poise_capture poise_core Ceres::ceres)
