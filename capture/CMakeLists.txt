# capture/: C11 plus one C++ bridge to OpenCV (*_cv.cpp) behind a C header.
file(GLOB POISE_CAPTURE_C CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
file(GLOB POISE_CAPTURE_CV CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_cv.cpp)
add_library(poise_capture STATIC ${POISE_CAPTURE_C} ${POISE_CAPTURE_CV})
set_target_properties(poise_capture PROPERTIES LINKER_LANGUAGE CXX)
target_include_directories(poise_capture PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(poise_capture PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(poise_capture PUBLIC poise_core apriltag::apriltag apriltag::apriltag-utils
                      ${OpenCV_LIBS} Threads::Threads)
