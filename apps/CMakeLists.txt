add_executable(rollerdem rollerdem.cpp)
target_link_libraries(rollerdem PRIVATE rollerdem_core CLI11::CLI11)
rollerdem_warnings(rollerdem)
