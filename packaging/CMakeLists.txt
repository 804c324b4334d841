# Installation layout (GNUInstallDirs) and the Debian package (CPack DEB).
#   bin/cubeplan, bin/cubeplan-cli, bin/cubeplan-mesh-import, bin/cubeplan-testbed-sim
#   share/cubeplan/resources/{scenarios,meshes,icons}  (found by scene::resourceDirectory())
#   share/applications/cubeplan.desktop, share/icons/hicolor/<size>/apps/cubeplan.png|svg
#   share/doc/cubeplan/{README.md,LICENSE,docs/*.md}
include(GNUInstallDirs)

foreach(target cubeplan cubeplan-cli cubeplan-mesh-import cubeplan-testbed-sim)
  if(TARGET ${target})
    install(TARGETS ${target} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT applications)
  endif()
endforeach()
install(DIRECTORY ${PROJECT_SOURCE_DIR}/resources/scenarios ${PROJECT_SOURCE_DIR}/resources/meshes
        DESTINATION ${CMAKE_INSTALL_DATADIR}/cubeplan/resources COMPONENT applications)
install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/cubeplan.desktop
        DESTINATION ${CMAKE_INSTALL_DATADIR}/applications COMPONENT applications)
foreach(size 16 24 32 48 64 128 256 512)
  set(png ${PROJECT_SOURCE_DIR}/resources/icons/cubeplan-${size}.png)
  if(EXISTS ${png})
    install(FILES ${png} DESTINATION ${CMAKE_INSTALL_DATADIR}/icons/hicolor/${size}x${size}/apps
            RENAME cubeplan.png COMPONENT applications)
  endif()
endforeach()
if(EXISTS ${PROJECT_SOURCE_DIR}/resources/icons/cubeplan.svg)
  install(FILES ${PROJECT_SOURCE_DIR}/resources/icons/cubeplan.svg
          DESTINATION ${CMAKE_INSTALL_DATADIR}/icons/hicolor/scalable/apps COMPONENT applications)
endif()
install(FILES ${PROJECT_SOURCE_DIR}/README.md ${PROJECT_SOURCE_DIR}/LICENSE
        DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT applications)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/docs
        COMPONENT applications FILES_MATCHING PATTERN "*.md")

set(CPACK_PACKAGE_NAME cubeplan)
set(CPACK_PACKAGE_VENDOR "CubePlan developers")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "CubePlan developers <cubeplan@localhost>")
set(CPACK_RESOURCE_FILE_LICENSE ${PROJECT_SOURCE_DIR}/LICENSE)
set(CPACK_GENERATOR DEB)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)  # runtime libraries found with dpkg-shlibdeps
# Qt loads its platform plugins (xcb, offscreen) at run time: dpkg-shlibdeps cannot see them.
set(CPACK_DEBIAN_PACKAGE_DEPENDS "fonts-dejavu-core, qt6-qpa-plugins")
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION
    "Plans the motions of small spacecraft near another object (docking, reconfiguration,\n\
 asteroid sampling) by cross-entropy optimisation of spline waypoints, with a 3-D desktop\n\
 application and a headless command line.")
set(CPACK_STRIP_FILES ON)
include(CPack)
