# capture/: C11 plus the C++ bridges to OpenCV (*_cv.cpp) behind C headers.
# The video and image codecs (OpenCV's videoio and imgcodecs, ~240 shared
# libraries between them) are the module poise_media.so, loaded on first use by
# media_loader.c: a command that decodes nothing does not load them. Calibration
# and projection (calib3d) link directly.
set(POISE_MEDIA_SOURCES video_cv.cpp image_cv.cpp track_cv.cpp)
file(GLOB POISE_CAPTURE_C CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)

add_library(poise_media MODULE ${POISE_MEDIA_SOURCES})
set_target_properties(poise_media PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY
                                                       ${CMAKE_BINARY_DIR}/lib)
target_include_directories(poise_media PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${OpenCV_INCLUDE_DIRS})
# Its own copy of poise_core, bound to itself (-Bsymbolic); every symbol it
# needs resolved when it is linked, not when it is loaded.
target_link_libraries(poise_media PRIVATE poise_core opencv_core opencv_imgproc opencv_imgcodecs
                      opencv_videoio)
target_link_options(poise_media PRIVATE -Wl,-Bsymbolic -Wl,--no-undefined)

add_library(poise_capture STATIC ${POISE_CAPTURE_C} calib_cv.cpp project_cv.cpp)
set_target_properties(poise_capture PROPERTIES LINKER_LANGUAGE CXX)
target_include_directories(poise_capture PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(poise_capture PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(poise_capture
                           PRIVATE POISE_MEDIA_MODULE_BUILT="$<TARGET_FILE:poise_media>")
target_link_libraries(poise_capture PUBLIC poise_core apriltag::apriltag apriltag::apriltag-utils
                      opencv_core opencv_imgproc opencv_calib3d Threads::Threads
                      ${CMAKE_DL_LIBS})
add_dependencies(poise_capture poise_media)
