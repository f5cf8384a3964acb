# The kernel menu: the one list of compile-time feature combinations that get built.
# Each entry is name:rotation:rolling:history:pair_table. "general" has everything and must stay; the
# others are the combinations the shipped scenes use (perf/ measures what each one saves).
set(ROLLERDEM_KERNEL_MENU
    "general:1:1:1:1"      # anything, e.g. seed 003 (two materials, rolling resistance)
    "rolling:1:1:1:0"      # seeds 001, 002: one material, rolling resistance
    "rot_hist:1:0:1:0"     # peers' benchmark scenes: friction with history, free rotation
    "locked_hist:0:0:1:0"  # seed 004: rotation locked
    "frictionless:0:0:0:0" # no tangential spring, no rotation (energy tests)
    CACHE STRING "name:rotation:rolling:history:pair_table entries")

# Writes generated/rollerdem_menu.hpp and one instantiation source per (entry, dimension); returns the list.
function(rollerdem_generate_menu out_var)
  set(gen ${CMAKE_CURRENT_BINARY_DIR}/generated)
  file(MAKE_DIRECTORY ${gen})
  set(xmacro "")
  set(sources "")
  foreach(entry IN LISTS ROLLERDEM_KERNEL_MENU)
    string(REPLACE ":" ";" f "${entry}")
    list(LENGTH f nf)
    if(NOT nf EQUAL 5)
      message(FATAL_ERROR "ROLLERDEM_KERNEL_MENU entry '${entry}' is not name:rot:roll:hist:table")
    endif()
    list(GET f 0 RD_NAME)
    list(GET f 1 RD_ROT)
    list(GET f 2 RD_ROLL)
    list(GET f 3 RD_HIST)
    list(GET f 4 RD_TABLE)
    if(RD_ROLL AND NOT RD_ROT)
      message(FATAL_ERROR "menu entry ${RD_NAME}: rolling resistance needs rotation")
    endif()
    string(APPEND xmacro " X(${RD_NAME}, ${RD_ROT}, ${RD_ROLL}, ${RD_HIST}, ${RD_TABLE})")
    foreach(RD_DIM 2 3)
      set(src ${gen}/engine_${RD_NAME}_${RD_DIM}d.cpp)
      configure_file(${CMAKE_CURRENT_SOURCE_DIR}/kernels/menu/instantiate.cpp.in ${src} @ONLY)
      list(APPEND sources ${src})
    endforeach()
  endforeach()
  if(NOT ROLLERDEM_KERNEL_MENU MATCHES "general:1:1:1:1")
    message(FATAL_ERROR "ROLLERDEM_KERNEL_MENU must contain general:1:1:1:1")
  endif()
  file(WRITE ${gen}/rollerdem_menu.hpp.tmp
       "// Generated from ROLLERDEM_KERNEL_MENU (kernels/menu/menu.cmake): do not edit.\n#pragma once\n"
       "#define RD_KERNEL_MENU(X)${xmacro}\n")
  configure_file(${gen}/rollerdem_menu.hpp.tmp ${gen}/rollerdem_menu.hpp COPYONLY)
  set(${out_var} ${sources} PARENT_SCOPE)
endfunction()
