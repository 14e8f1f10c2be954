cmake_minimum_required(VERSION 3.18)
project(kire VERSION 0.2.0 LANGUAGES C)
include(GNUInstallDirs)

set(CMAKE_C_STANDARD 17)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(KIRE_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(KIRE_WERROR "Treat warnings as errors" OFF)
option(KIRE_WITH_PLOT "Build the blocks plot (needs cairo)" ON)
option(KIRE_SHARED "Build the shared library libkire.so next to the static one" ON)

add_compile_options(-Wall -Wextra -Wshadow -Wno-unused-parameter)
add_compile_definitions(_POSIX_C_SOURCE=200809L _DEFAULT_SOURCE)
if(KIRE_WERROR)
  add_compile_options(-Werror)
endif()
if(KIRE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(PkgConfig REQUIRED)
pkg_check_modules(FFMPEG REQUIRED IMPORTED_TARGET libavformat libavcodec libswscale libavutil)
if(KIRE_WITH_PLOT)
  pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
endif()
find_library(XNNPACK_LIB XNNPACK)
find_library(PTHREADPOOL_LIB pthreadpool)
find_path(XNNPACK_INCLUDE xnnpack.h)
find_package(Threads REQUIRED)

file(GLOB KIRE_SOURCES CONFIGURE_DEPENDS
  src/core/*.c src/nn/*.c src/image/*.c src/pose/*.c src/io/*.c src/track/*.c src/motion/*.c src/fit/*.c src/convert/*.c src/render/*.c src/blocks/*.c src/emphasis/*.c src/mmd/*.c src/score/*.c src/body/*.c src/silhouette/*.c)
if(KIRE_WITH_PLOT)
  list(APPEND KIRE_SOURCES src/plot/plot.c)
else()
  list(APPEND KIRE_SOURCES src/plot/plot_none.c)
endif()

# One set of objects, position-independent, for both libraries.
add_library(kire_objects OBJECT ${KIRE_SOURCES})
set_target_properties(kire_objects PROPERTIES POSITION_INDEPENDENT_CODE ON C_VISIBILITY_PRESET hidden)
target_include_directories(kire_objects PUBLIC include PRIVATE src)
target_link_libraries(kire_objects PUBLIC PkgConfig::FFMPEG Threads::Threads m)
if(KIRE_WITH_PLOT)
  target_link_libraries(kire_objects PUBLIC PkgConfig::CAIRO)
endif()
set(KIRE_MODEL_DIR "${CMAKE_SOURCE_DIR}/models" CACHE PATH "Folder with the BlazePose models in the build tree")
set(KIRE_INSTALLED_MODEL_DIR "${CMAKE_INSTALL_FULL_DATADIR}/kire/models")
target_compile_definitions(kire_objects PRIVATE KIRE_MODEL_DIR_DEFAULT="${KIRE_MODEL_DIR}"
  KIRE_MODEL_DIR_INSTALLED="${KIRE_INSTALLED_MODEL_DIR}" KIRE_BUILDING=1)
if(XNNPACK_LIB AND PTHREADPOOL_LIB AND XNNPACK_INCLUDE)
  target_compile_definitions(kire_objects PRIVATE KIRE_HAVE_XNNPACK=1)
  target_link_libraries(kire_objects PUBLIC ${XNNPACK_LIB} ${PTHREADPOOL_LIB})
  message(STATUS "XNNPACK: ${XNNPACK_LIB}")
else()
  message(WARNING "XNNPACK not found: only the reference kernels will be built")
endif()

# The static library: the CLI, tests and benchmarks link it (every symbol).
add_library(kire STATIC)
target_link_libraries(kire PUBLIC kire_objects)
target_include_directories(kire PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/include>)

# The shared library: exports kire.h's declarations only (KIRE_API).
if(KIRE_SHARED)
  add_library(kire_shared SHARED)
  target_link_libraries(kire_shared PRIVATE kire_objects)
  set_target_properties(kire_shared PROPERTIES OUTPUT_NAME kire VERSION ${PROJECT_VERSION}
                        SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
  install(TARGETS kire_shared LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
endif()

# The command line: a user of kire.h only (no src/ on its include path);
# with libmicrohttpd it also carries Kire Studio (src/studio/, the page in studio/).
add_executable(kire_cli src/cli/main.c)
set_target_properties(kire_cli PROPERTIES OUTPUT_NAME kire)
target_link_libraries(kire_cli PRIVATE kire)
pkg_check_modules(MHD IMPORTED_TARGET libmicrohttpd)
if(MHD_FOUND)
  target_sources(kire_cli PRIVATE src/studio/server.c src/studio/jobs.c)
  target_link_libraries(kire_cli PRIVATE PkgConfig::MHD)
  target_compile_definitions(kire_cli PRIVATE KIRE_HAVE_STUDIO=1 KIRE_STUDIO_DIR_DEFAULT="${CMAKE_SOURCE_DIR}/studio")
  message(STATUS "Kire Studio: libmicrohttpd ${MHD_VERSION}")
else()
  message(WARNING "libmicrohttpd not found: kire studio is not built (apt-get install libmicrohttpd-dev)")
endif()

# cmake --install: the program, both libraries, kire.h, kire.pc, kire.1, the models.
set(KIRE_PC_REQUIRES "libavformat libavcodec libswscale libavutil")
if(KIRE_WITH_PLOT)
  string(APPEND KIRE_PC_REQUIRES " cairo")
endif()
set(KIRE_PC_LIBS_PRIVATE "-lm -lpthread")
if(XNNPACK_LIB AND PTHREADPOOL_LIB AND XNNPACK_INCLUDE)
  set(KIRE_PC_LIBS_PRIVATE "-lXNNPACK -lpthreadpool ${KIRE_PC_LIBS_PRIVATE}")
endif()
configure_file(data/kire.pc.in ${CMAKE_BINARY_DIR}/kire.pc @ONLY)
install(TARGETS kire_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS kire ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES include/kire.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${CMAKE_BINARY_DIR}/kire.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
install(FILES data/kire.1 DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
install(DIRECTORY models/ DESTINATION ${CMAKE_INSTALL_DATADIR}/kire/models FILES_MATCHING PATTERN "*.tflite")
if(MHD_FOUND)
  install(FILES studio/index.html studio/studio.js studio/studio.css studio/character.js DESTINATION ${CMAKE_INSTALL_DATADIR}/kire/studio)
  install(FILES studio/node_modules/three/build/three.module.js studio/node_modules/three/build/three.core.js
          DESTINATION ${CMAKE_INSTALL_DATADIR}/kire/studio/node_modules/three/build OPTIONAL)
  install(FILES studio/node_modules/three/LICENSE DESTINATION ${CMAKE_INSTALL_DATADIR}/kire/studio/node_modules/three OPTIONAL)
  install(FILES studio/node_modules/three/examples/jsm/utils/BufferGeometryUtils.js studio/node_modules/three/examples/jsm/utils/SkeletonUtils.js
          DESTINATION ${CMAKE_INSTALL_DATADIR}/kire/studio/node_modules/three/examples/jsm/utils OPTIONAL)
  install(FILES studio/node_modules/three/examples/jsm/loaders/BVHLoader.js studio/node_modules/three/examples/jsm/loaders/GLTFLoader.js
          DESTINATION ${CMAKE_INSTALL_DATADIR}/kire/studio/node_modules/three/examples/jsm/loaders OPTIONAL)
  install(FILES studio/node_modules/three/examples/jsm/controls/OrbitControls.js
          DESTINATION ${CMAKE_INSTALL_DATADIR}/kire/studio/node_modules/three/examples/jsm/controls OPTIONAL)
endif()

add_executable(kire_bench bench/bench_pose.c)
target_link_libraries(kire_bench PRIVATE kire)
target_include_directories(kire_bench PRIVATE src)
target_compile_definitions(kire_bench PRIVATE KIRE_SHARED_DATA="${CMAKE_SOURCE_DIR}/../shared/data")

add_executable(kire_bench_solve bench/bench_solve.c)
target_include_directories(kire_bench_solve PRIVATE src)
target_link_libraries(kire_bench_solve PRIVATE kire)

add_executable(kire_bench_emphasis bench/bench_emphasis.c)
target_include_directories(kire_bench_emphasis PRIVATE src)
target_link_libraries(kire_bench_emphasis PRIVATE kire)
target_compile_definitions(kire_bench_emphasis PRIVATE KIRE_SHARED_DATA="${CMAKE_SOURCE_DIR}/../shared/data")

add_executable(kire_bench_silhouette bench/bench_silhouette.c)
target_include_directories(kire_bench_silhouette PRIVATE src)
target_link_libraries(kire_bench_silhouette PRIVATE kire m)

add_executable(kire_bench_snap bench/bench_snap.c)
target_include_directories(kire_bench_snap PRIVATE src)
target_link_libraries(kire_bench_snap PRIVATE kire m)
target_compile_definitions(kire_bench_snap PRIVATE KIRE_SHARED_DATA="${CMAKE_SOURCE_DIR}/../shared/data")

enable_testing()
add_subdirectory(tests)
