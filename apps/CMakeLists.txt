# The command line's sweep and planner as a library, so that tests call them too.
add_library(rollerdem_apps STATIC sweep.cpp plan.cpp)
target_link_libraries(rollerdem_apps PUBLIC rollerdem_core)
target_include_directories(rollerdem_apps PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(rollerdem_apps PRIVATE ROLLERDEM_SCRIPTS_DIR="${PROJECT_SOURCE_DIR}/scripts")
rollerdem_warnings(rollerdem_apps)

add_executable(rollerdem rollerdem.cpp)
target_link_libraries(rollerdem PRIVATE rollerdem_apps CLI11::CLI11)
rollerdem_warnings(rollerdem)
target_compile_definitions(rollerdem PRIVATE ROLLERDEM_SCENES_DIR="${PROJECT_SOURCE_DIR}/apps/scenes"
                                             ROLLERDEM_SCRIPTS_DIR="${PROJECT_SOURCE_DIR}/scripts")
