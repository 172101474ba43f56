# make install / make deb (docs/bring-up.md): FHS paths under
# CMAKE_INSTALL_PREFIX (PREFIX in the Makefile), DESTDIR honoured.
include(GNUInstallDirs)

# The lab PC's tools. The emulators (tars-lab, tars-puma-emu,
# tars-master-emu) are development tools and stay in the build tree.
set(TARS_INSTALL_TOOLS tars-server tars-client tars-plan tars-keygen tars-kin tars-render
    tars-status tars-capture-probe)
foreach(t ${TARS_INSTALL_TOOLS})
  if(TARGET ${t})
    install(TARGETS ${t} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
endforeach()

# /etc is /etc for a /usr prefix (FHS), PREFIX/etc otherwise. Decided when
# CMake configures: the Makefile's install and deb targets configure with
# their prefix first.
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(TARS_ETC /etc)
else()
  set(TARS_ETC ${CMAKE_INSTALL_FULL_SYSCONFDIR})
endif()
install(FILES server.conf master.conf DESTINATION ${TARS_ETC}/tars)
install(FILES 70-tars.rules DESTINATION ${TARS_ETC}/udev/rules.d)
install(FILES 60-tars-net.conf DESTINATION ${TARS_ETC}/sysctl.d)
# Units where systemd looks for package units (/usr/lib/systemd/system).
foreach(u tars-server tars-master)
  configure_file(${u}.service.in ${CMAKE_CURRENT_BINARY_DIR}/${u}.service @ONLY)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/${u}.service DESTINATION lib/systemd/system)
endforeach()
install(DIRECTORY ${CMAKE_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR} FILES_MATCHING
        PATTERN "*.md")
install(FILES ${CMAKE_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})

# make deb: one package with everything a lab PC needs, dependencies from
# the binaries' shared libraries (dpkg-shlibdeps).
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME tars)
set(CPACK_PACKAGE_VERSION 0.1.0)
set(CPACK_PACKAGE_CONTACT "TARS maintainers <tars@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "Augmented-reality telerobotics: stereo server, operator client, tools")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "adduser")
set(CPACK_DEBIAN_PACKAGE_SECTION science)
# conffiles: dpkg keeps a lab's edits of /etc/tars and the udev serials.
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA ${CMAKE_CURRENT_SOURCE_DIR}/postinst
    ${CMAKE_CURRENT_SOURCE_DIR}/postrm ${CMAKE_CURRENT_SOURCE_DIR}/conffiles)
set(CPACK_STRIP_FILES TRUE)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION TRUE)
set(CPACK_OUTPUT_FILE_PREFIX ${CMAKE_BINARY_DIR}/deb)
include(CPack)
