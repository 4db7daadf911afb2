# cmake -DBUILD_DIR=... -DSOURCE_DIR=... -DWORK=... -DGENERATOR=... -DSETTINGS=<cache script>
#       -DARCH=... -P installed_package.cmake
#
# A user's view of the package: mograd's build installed into an empty prefix, and docs/library.md's
# example (examples/, its own project) configured by a fresh CMake that is told of that prefix
# alone, built and run. Fails if an install rule, a header, a dependency of the package's
# config or a link library is missing, if the example compiles against the source tree instead
# of the prefix, if mograd's warnings reach it or its -march does not, or if a version the
# package is not compatible with is accepted.
cmake_minimum_required(VERSION 3.25)
set(prefix ${WORK}/prefix)
file(REMOVE_RECURSE ${WORK})  # no file of an earlier run may stand in for a missing rule
file(MAKE_DIRECTORY ${WORK})

# Runs a command; on failure shows its output and stops the test.
function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}):\n${out}")
  endif()
  set(out "${out}" PARENT_SCOPE)
endfunction()

run("cmake --install" ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})
foreach(file include/autograd/ops.h include/layers/lstm.h include/train/io/checkpoint.h
             lib/libmograd_train.a lib/cmake/mograd/mogradConfig.cmake
             lib/cmake/mograd/mogradConfigVersion.cmake bin/mograd)
  if(NOT EXISTS ${prefix}/${file})
    message(FATAL_ERROR "not installed: ${file}")
  endif()
endforeach()
if(EXISTS ${prefix}/include/train/cli)
  message(FATAL_ERROR "the program's own headers (train/cli/) were installed")
endif()
# Every mograd header an installed header includes is installed too.
file(GLOB_RECURSE headers RELATIVE ${prefix}/include ${prefix}/include/*.h)
foreach(header IN LISTS headers)
  file(STRINGS ${prefix}/include/${header} includes REGEX "^#include \"")
  foreach(line IN LISTS includes)
    string(REGEX REPLACE "^#include \"([^\"]+)\".*" "\\1" included "${line}")
    if(NOT EXISTS ${prefix}/include/${included})
      message(FATAL_ERROR "${header} includes ${included}, which is not installed")
    endif()
  endforeach()
endforeach()

# The installed program runs, built for the same instruction set.
run("mograd info --cpu" ${prefix}/bin/mograd info --cpu)
string(FIND "${out}" "\nbuild   -march=${ARCH}\n" arch)
if(arch EQUAL -1)
  message(FATAL_ERROR "the installed mograd does not say it was built with -march=${ARCH}:\n${out}")
endif()

run("configuring examples/ against the prefix" ${CMAKE_COMMAND} -S ${SOURCE_DIR}/examples -B ${WORK}/build
    -G ${GENERATOR} -C ${SETTINGS} -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_EXPORT_COMPILE_COMMANDS=ON)
file(STRINGS ${WORK}/build/CMakeCache.txt found REGEX "^mograd_DIR:")
if(NOT found STREQUAL "mograd_DIR:PATH=${prefix}/lib/cmake/mograd")
  message(FATAL_ERROR "examples/ found another mograd: ${found}")
endif()
file(READ ${WORK}/build/compile_commands.json commands)
string(FIND "${commands}" "-isystem ${prefix}/include " installed_headers)
string(FIND "${commands}" "-I${SOURCE_DIR}" tree_headers)
if(installed_headers EQUAL -1 OR NOT tree_headers EQUAL -1)
  message(FATAL_ERROR "the example does not compile against the installed headers alone:\n${commands}")
endif()
string(FIND "${commands}" " -march=${ARCH} " arch)
string(FIND "${commands}" " -Wall " warnings)
if((ARCH AND arch EQUAL -1) OR NOT warnings EQUAL -1)
  message(FATAL_ERROR "a program built against mograd needs -march=${ARCH} and none of mograd's warnings:\n${commands}")
endif()
run("building examples/" ${CMAKE_COMMAND} --build ${WORK}/build -j2)

# The example trains (its exit status says whether the loss fell below half the noise's) and
# saves a checkpoint.
run("train_tiny_model" ${WORK}/build/train_tiny_model ${WORK}/tiny.h5)
if(NOT out MATCHES "^MSE [0-9.]+ -> [0-9.]+ \\(the noise's own: 0.04\\)\n$")
  message(FATAL_ERROR "train_tiny_model printed:\n${out}")
endif()
file(SIZE ${WORK}/tiny.h5 size)
message(STATUS "installed, built against, ran: ${out}checkpoint of ${size} bytes")

# The version file refuses what 0.1 is not compatible with.
file(WRITE ${WORK}/v1/CMakeLists.txt "cmake_minimum_required(VERSION 3.25)\nproject(v1 NONE)\n"
           "find_package(mograd 1.0 QUIET)\nif(mograd_FOUND)\n  message(FATAL_ERROR accepted)\nendif()\n")
run("find_package(mograd 1.0)" ${CMAKE_COMMAND} -S ${WORK}/v1 -B ${WORK}/v1/build -DCMAKE_PREFIX_PATH=${prefix})
