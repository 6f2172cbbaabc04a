# Writes the code version (git describe of the source tree) into version.cpp, run as
# `cmake -DSRC=... -DTEMPLATE=... -DOUT=... -P code_version.cmake` at configure time and
# again at every build, so that results.h5's code_version names the commit the program
# was built from and not the one its build tree was configured at. configure_file leaves
# OUT untouched when the text is unchanged, so an unchanged version recompiles nothing.
execute_process(COMMAND git describe --always --dirty --tags
                WORKING_DIRECTORY ${SRC}
                OUTPUT_VARIABLE HYDROSPH_GIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT HYDROSPH_GIT)
  set(HYDROSPH_GIT "unknown")
endif()
configure_file(${TEMPLATE} ${OUT} @ONLY)
