# package/: what `cmake --install` and `cpack -G DEB` ship (issue 18). The layout is fixed,
# because the binary finds its folders from its own place (io/data_dirs.hpp):
#   bin/auvtune
#   share/auvtune/{config,web,assets}
#   share/doc/auvtune/{README.md,PROTOCOL.md,openapi.json}
# (the executable's own rule is in app/CMakeLists.txt).
set(AUVTUNE_SHARE share/auvtune)

install(DIRECTORY ${PROJECT_SOURCE_DIR}/config/ DESTINATION ${AUVTUNE_SHARE}/config)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/assets/ DESTINATION ${AUVTUNE_SHARE}/assets)
install(FILES ${PROJECT_SOURCE_DIR}/README.md ${PROJECT_SOURCE_DIR}/server/PROTOCOL.md
              ${PROJECT_SOURCE_DIR}/server/openapi.json
        DESTINATION share/doc/auvtune)

# The dashboard is built after configuring (scripts/setup_web.sh runs after the C++ build), so
# whether web/dist exists is decided when installing, not here. Without it the placeholder page
# is installed, as `serve` from the build tree serves it.
install(CODE "
  set(auvtune_web \"${PROJECT_SOURCE_DIR}/web/dist\")
  if(NOT EXISTS \"\${auvtune_web}/index.html\")
    message(STATUS \"web/dist is not built (scripts/setup_web.sh): installing the placeholder page\")
    set(auvtune_web \"${PROJECT_SOURCE_DIR}/web/placeholder\")
  endif()
  file(INSTALL DESTINATION \"\${CMAKE_INSTALL_PREFIX}/${AUVTUNE_SHARE}/web\" TYPE DIRECTORY
       FILES \"\${auvtune_web}/\")
")

# The .deb. Its dependencies are the Debian 12 packages of the shared libraries the binary
# links (readelf -d: NEEDED; ldd for the file; dpkg -S for its package), with the lower bounds
# dpkg-shlibdeps gives, plus the font the report's text uses (render/plot/font.hpp). Boost,
# Eigen, nlohmann-json and CLI11 are header-only here; LLVM and glapi come in through
# libosmesa6's own dependencies, zstd is linked by the MCAP writer (io/mcap_writer.cpp).
# tests/install/test_install.py checks each NEEDED library's package is listed.
set(AUVTUNE_DEB_DEPENDS
  "libbullet3.24 (>= 3.24+dfsg)"  # libBulletCollision-float64, libLinearMath-float64
  "libc6 (>= 2.35)"
  "libfreetype6 (>= 2.2.1)"
  "libgcc-s1 (>= 3.0)"
  "libnlopt-cxx0 (>= 2.7.1)"
  "libosmesa6 (>= 10.2~)"
  "libpng16-16 (>= 1.6.2-1)"
  "libstdc++6 (>= 12)"
  "libzstd1 (>= 1.5.2)"  # libzstd.so.1 (shlibs of Debian 12's libzstd1)
  "fonts-dejavu-core")  # /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf
list(JOIN AUVTUNE_DEB_DEPENDS ", " CPACK_DEBIAN_PACKAGE_DEPENDS)

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME auvtune)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "Simulator and tuning tool for the attitude controllers of a small AUV")
set(CPACK_PACKAGE_CONTACT "auvtune maintainers <auvtune@invalid>" CACHE STRING
    "The Maintainer field of the .deb")
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)  # auvtune_<version>_<arch>.deb
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
include(CPack)
