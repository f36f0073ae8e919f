# clients/web — oldex-web, the web console (docs/web.md): an HTTP gateway (cpp-httplib, from
# Debian's libcpp-httplib-dev) in front of oldex-server, serving the page in assets/.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)

set(WEB_ASSETS ${CMAKE_CURRENT_SOURCE_DIR}/assets/index.html ${CMAKE_CURRENT_SOURCE_DIR}/assets/app.js
               ${CMAKE_CURRENT_SOURCE_DIR}/assets/style.css ${CMAKE_CURRENT_SOURCE_DIR}/assets/favicon.svg)
string(REPLACE ";" "|" WEB_ASSET_LIST "${WEB_ASSETS}")
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/assets.cc
  COMMAND ${CMAKE_COMMAND} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/assets.cc "-DFILES=${WEB_ASSET_LIST}"
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_assets.cmake
  DEPENDS ${WEB_ASSETS} ${PROJECT_SOURCE_DIR}/cmake/embed_assets.cmake
  COMMENT "Embedding the web console's page"
  VERBATIM)

oldex_library(oldex_web SOURCES gateway.cc event_pump.cc svg.cc ${CMAKE_CURRENT_BINARY_DIR}/assets.cc
  DEPS oldex_client_connection oldex_api_queries oldex_iti oldex_iti_proto oldex_api_proto
       PkgConfig::HTTPLIB spdlog::spdlog)
oldex_executable(oldex-web SOURCES main.cc DEPS oldex_web CLI11::CLI11 spdlog::spdlog)
