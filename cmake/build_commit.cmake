# Run at every build (train/CMakeLists.txt, target mograd_build_commit): writes OUT, a header
# naming mograd's VERSION and the commit the sources in SRC are at, and whether tracked files
# differ from it, so
# that a report names the commit its binary was built from, wherever the binary is run from.
# The file is rewritten only when that changes, so an unchanged tree recompiles nothing.
execute_process(COMMAND git -C "${SRC}" rev-parse --short HEAD OUTPUT_VARIABLE commit
                OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE failed)
if(failed OR commit STREQUAL "")
  set(commit "unknown")  # a tarball, or no git
else()
  execute_process(COMMAND git -C "${SRC}" status --porcelain --untracked-files=no OUTPUT_VARIABLE changes
                  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(NOT changes STREQUAL "")
    string(APPEND commit " (with uncommitted changes)")
  endif()
endif()
file(CONFIGURE OUTPUT "${OUT}" CONTENT "#pragma once\n#define MOGRAD_VERSION \"${VERSION}\"\n#define MOGRAD_BUILD_COMMIT \"${commit}\"\n" @ONLY)
