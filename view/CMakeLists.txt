# colibri::view: the live view of a flight (docs/view.md), a page served with cpp-httplib.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(nlohmann_json 3 REQUIRED)

# The page and its npm dependencies (npm ci --prefix view/web, which ./run.sh runs), copied into the
# build tree: the server reads them from there, and a page loads nothing from anywhere else.
set(COLIBRI_NPM_MODULES ${CMAKE_CURRENT_SOURCE_DIR}/web/node_modules CACHE PATH "the live view's npm packages")
set(view_web ${CMAKE_CURRENT_BINARY_DIR}/web)
foreach(dep uplot/dist/uPlot.iife.min.js uplot/dist/uPlot.min.css)
  if(NOT EXISTS ${COLIBRI_NPM_MODULES}/${dep})
    message(FATAL_ERROR "${COLIBRI_NPM_MODULES}/${dep} is missing: run `npm ci --prefix view/web` (./run.sh does)")
  endif()
  get_filename_component(name ${dep} NAME)
  configure_file(${COLIBRI_NPM_MODULES}/${dep} ${view_web}/${name} COPYONLY)
endforeach()
foreach(page index.html view.js view.css)
  configure_file(${CMAKE_CURRENT_SOURCE_DIR}/web/${page} ${view_web}/${page} COPYONLY)
endforeach()

add_library(colibri_view src/feed.cpp src/server.cpp src/overlay.cpp)
add_library(colibri::view ALIAS colibri_view)
target_include_directories(colibri_view PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_definitions(colibri_view PRIVATE COLIBRI_VIEW_WEB_DIR="${view_web}")
target_link_libraries(colibri_view PUBLIC colibri::core colibri::vision opencv_core
                      PRIVATE colibri::flight PkgConfig::HTTPLIB nlohmann_json::nlohmann_json opencv_imgproc opencv_imgcodecs)
colibri_target_defaults(colibri_view)
