cmake_minimum_required(VERSION 3.18)
project(poise VERSION 0.1.0 LANGUAGES C CXX)

# Release unless asked otherwise: the solver and the renderer are hot loops.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

option(POISE_WERROR "Treat warnings as errors (CI)" OFF)
option(POISE_SANITIZE "Build with AddressSanitizer + UBSan" OFF)
option(POISE_FUZZ "Build libFuzzer harnesses (needs clang)" OFF)
set(POISE_SHARED_DATA "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH
    "Third-party test data (../shared/data); never copied into the project")

# Position-independent code throughout: poise_core is linked into the media
# module (capture/CMakeLists.txt) as well as into the programs.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

add_compile_options(-Wall -Wextra)
if(POISE_WERROR)
  add_compile_options(-Werror)
endif()
if(POISE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(PkgConfig REQUIRED)
pkg_check_modules(JANSSON REQUIRED IMPORTED_TARGET jansson)
find_package(apriltag REQUIRED)
find_package(Ceres REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d)
find_package(Threads REQUIRED)

enable_testing()

add_subdirectory(core)
add_subdirectory(capture)
add_subdirectory(fit)
add_subdirectory(data-synthetic)
add_subdirectory(tools)
add_subdirectory(tests)
add_subdirectory(bench)
