add_executable(rollerdem rollerdem.cpp sweep.cpp)
target_link_libraries(rollerdem PRIVATE rollerdem_core CLI11::CLI11)
rollerdem_warnings(rollerdem)
target_include_directories(rollerdem PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(rollerdem PRIVATE ROLLERDEM_SCENES_DIR="${PROJECT_SOURCE_DIR}/apps/scenes"
                                             ROLLERDEM_SCRIPTS_DIR="${PROJECT_SOURCE_DIR}/scripts")
