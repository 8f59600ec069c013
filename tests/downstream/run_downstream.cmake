# Installs the build tree to a scratch prefix, then configures, builds and runs a downstream
# project against it with find_package(BulletFEM) (cmake -P, from tests/CMakeLists.txt).
#   BUILD_DIR               the BulletFEM build tree
#   NAME                    names the scratch folders BUILD_DIR/NAME-prefix and BUILD_DIR/NAME-build
#   SOURCE_DIR              the downstream project, or
#   README                  a README.md: the project is its snippet blocks (readme_snippet.cmake)
#   DISABLE_PACKAGES        comma-separated packages find_package must not find
#                           (CMAKE_DISABLE_FIND_PACKAGE_<name>): what the package must not need
#   EXPECT_CONFIGURE_ERROR  the configure must fail, its output matching this regex
#   PROGRAM                 the executable the project builds (default: downstream)
#   EXPECT_OUTPUT           the program's output must match this regex
set(prefix "${BUILD_DIR}/${NAME}-prefix")
set(work "${BUILD_DIR}/${NAME}-build")
file(REMOVE_RECURSE "${prefix}" "${work}")
execute_process(COMMAND "${CMAKE_COMMAND}" --install "${BUILD_DIR}" --prefix "${prefix}" RESULT_VARIABLE rc OUTPUT_QUIET)
if(rc)
  message(FATAL_ERROR "install failed: ${rc}")
endif()

if(README)
  include("${CMAKE_CURRENT_LIST_DIR}/readme_snippet.cmake")
  set(SOURCE_DIR "${work}-src")
  file(REMOVE_RECURSE "${SOURCE_DIR}")
  readme_snippet_project("${README}" "${SOURCE_DIR}")
endif()

set(disabled "")
string(REPLACE "," ";" packages "${DISABLE_PACKAGES}")
foreach(package IN LISTS packages)
  list(APPEND disabled "-DCMAKE_DISABLE_FIND_PACKAGE_${package}=ON")
endforeach()
execute_process(COMMAND "${CMAKE_COMMAND}" -S "${SOURCE_DIR}" -B "${work}" -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_BUILD_TYPE=Release ${disabled}
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
message("${out}")
if(EXPECT_CONFIGURE_ERROR)
  if(NOT rc)
    message(FATAL_ERROR "downstream configure succeeded; expected an error matching '${EXPECT_CONFIGURE_ERROR}'")
  endif()
  if(NOT out MATCHES "${EXPECT_CONFIGURE_ERROR}")
    message(FATAL_ERROR "downstream configure failed without saying '${EXPECT_CONFIGURE_ERROR}'")
  endif()
  return()
endif()
if(rc)
  message(FATAL_ERROR "downstream configure failed: ${rc}")
endif()
execute_process(COMMAND "${CMAKE_COMMAND}" --build "${work}" RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "downstream build failed: ${rc}")
endif()
if(NOT PROGRAM)
  set(PROGRAM downstream)
endif()
set(program "${work}/${PROGRAM}")
execute_process(COMMAND "${program}" RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
message("${out}")
if(rc)
  message(FATAL_ERROR "downstream program failed: ${rc}")
endif()
if(EXPECT_OUTPUT AND NOT out MATCHES "${EXPECT_OUTPUT}")
  message(FATAL_ERROR "downstream program's output does not match '${EXPECT_OUTPUT}'")
endif()
