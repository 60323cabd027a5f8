# The GL agreement tests a second time on Mesa's softpipe (GALLIUM_DRIVER=softpipe, the same EGL
# path), with the same thresholds: test names end in ".softpipe", label "gl-softpipe" (matched by
# both `ctest -L gl` and `ctest -L softpipe`). Every render checks that GL_RENDERER contains the
# GALLIUM_DRIVER asked for (tests/gl_test_support.h), so a driver variable that is silently
# ignored fails instead of testing llvmpipe twice. The unsuffixed runs use the machine's default
# driver: llvmpipe on CI, a GPU's where there is one. (One property value each: gtest_discover_tests
# splits list values.)
set(shadediff_gl_driver_tests gl_agreement_test gl_texture_test gl_aov_test gl_facing_test)
foreach(t IN LISTS shadediff_gl_driver_tests)
  # Mipmap level selection is not compared with `ray --lod quad` on softpipe: it takes GL's
  # other permitted approximation of the scale factor (docs/gl-drivers.md, "Mipmaps").
  set(filter "")
  if(t STREQUAL "gl_texture_test")
    set(filter TEST_FILTER "-MipmappedFilters/GlMipmap.AgreesWithRayCasterQuadLod/*")
  endif()
  gtest_discover_tests(${t} TEST_SUFFIX .softpipe DISCOVERY_TIMEOUT 60 ${filter}
    PROPERTIES LABELS gl-softpipe ENVIRONMENT GALLIUM_DRIVER=softpipe)
endforeach()

# The tests that query the driver with raw GL (tests/gl_driver_probe.h).
target_link_libraries(gl_aov_test PRIVATE PkgConfig::EPOXY)
target_link_libraries(gl_facing_test PRIVATE PkgConfig::EPOXY)
