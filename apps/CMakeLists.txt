# The command line's sweep and planner as a library, so that tests call them too.
add_library(rollerdem_apps STATIC sweep.cpp plan.cpp mpi_world.cpp reproduce.cpp)
target_link_libraries(rollerdem_apps PUBLIC rollerdem_core)
# sweeps over MPI ranks (apps/mpi_world.hpp) when an MPI is installed (Debian: libopenmpi-dev); without, a world of one
find_package(MPI COMPONENTS C QUIET)
if(MPI_C_FOUND)
  target_link_libraries(rollerdem_apps PUBLIC MPI::MPI_C)
  target_compile_definitions(rollerdem_apps PRIVATE ROLLERDEM_HAVE_MPI=1)
  message(STATUS "rollerdem: sweeps over MPI with ${MPI_C_LIBRARIES}")
else()
  target_compile_definitions(rollerdem_apps PRIVATE ROLLERDEM_HAVE_MPI=0)
  message(STATUS "rollerdem: no MPI found: sweeps run in one process (install libopenmpi-dev for mpirun sweeps)")
endif()
target_include_directories(rollerdem_apps PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(rollerdem_apps PRIVATE ROLLERDEM_SCRIPTS_DIR="${PROJECT_SOURCE_DIR}/scripts")
rollerdem_warnings(rollerdem_apps)

add_executable(rollerdem rollerdem.cpp)
target_link_libraries(rollerdem PRIVATE rollerdem_apps CLI11::CLI11)
rollerdem_warnings(rollerdem)
target_compile_definitions(rollerdem PRIVATE ROLLERDEM_SCENES_DIR="${PROJECT_SOURCE_DIR}/apps/scenes"
                                             ROLLERDEM_SCRIPTS_DIR="${PROJECT_SOURCE_DIR}/scripts")

if(ROLLERDEM_PYTHON)
  add_subdirectory(python)
endif()
