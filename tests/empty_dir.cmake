# Empties (or makes) the directory DIR: the tests' TMPDIR, before a ctest run (tests/CMakeLists.txt).
if(NOT DIR)
  message(FATAL_ERROR "empty_dir.cmake: no DIR given")
endif()
file(REMOVE_RECURSE ${DIR})
file(MAKE_DIRECTORY ${DIR})
