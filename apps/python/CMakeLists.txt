# The Python module (docs/python.md): _rollerdem (pybind11) and the pure-Python package around it, laid out as
# build/python/rollerdem/, which scripts/setup.sh puts on Python's path.
# The Python the module is for: Debian's (its numpy, h5py and pytest are the set-up's packages), not one a
# pyenv or virtualenv puts first on PATH; -DROLLERDEM_PYTHON_EXECUTABLE=... picks another.
if(EXISTS /usr/bin/python3)
  set(_rd_python /usr/bin/python3)
else()
  find_program(_rd_python NAMES python3)
endif()
set(ROLLERDEM_PYTHON_EXECUTABLE "${_rd_python}" CACHE FILEPATH "the Python interpreter the module is built for and tested with")
set(PYTHON_EXECUTABLE "${ROLLERDEM_PYTHON_EXECUTABLE}")
find_package(pybind11 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(STATUS "rollerdem: no pybind11 found: the Python module is not built (Debian: pybind11-dev python3-dev)")
  return()
endif()
pybind11_add_module(_rollerdem module.cpp)
target_link_libraries(_rollerdem PRIVATE rollerdem_core)
rollerdem_warnings(_rollerdem)
set(ROLLERDEM_PYTHON_DIR ${PROJECT_BINARY_DIR}/python CACHE INTERNAL "the folder holding the rollerdem Python package")
set_target_properties(_rollerdem PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${ROLLERDEM_PYTHON_DIR}/rollerdem)
configure_file(rollerdem/__init__.py ${ROLLERDEM_PYTHON_DIR}/rollerdem/__init__.py COPYONLY)
# sweeps from Python run the command line
file(GENERATE OUTPUT ${ROLLERDEM_PYTHON_DIR}/rollerdem/_paths.py CONTENT "EXECUTABLE = \"$<TARGET_FILE:rollerdem>\"\n")
add_dependencies(_rollerdem rollerdem)
message(STATUS "rollerdem: Python module in ${ROLLERDEM_PYTHON_DIR} (pybind11 ${pybind11_VERSION}, Python ${PYTHON_VERSION_STRING}${Python_VERSION})")
