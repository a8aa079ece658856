# sources of the rig layer: rig files, applying a rig to angles, the standard rigs, glTF skins, and
# the shipped rigs (rigs/KIND-SIDE.json), built in as text (cmake/embed_rigs.cmake, rerun when a
# rig file changes) so that --rig NAME needs no file at run time.
target_sources(handretarget PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/rig.cpp
  ${CMAKE_CURRENT_LIST_DIR}/standard_rigs.cpp
  ${CMAKE_CURRENT_LIST_DIR}/gltf_rig.cpp
  ${CMAKE_CURRENT_LIST_DIR}/shipped_rigs.cpp
)
set(HANDRETARGET_SHIPPED_RIGS openxr xr-hands webxr-generic-hand vrm1)
set(_hr_rig_files)
foreach(_hr_kind ${HANDRETARGET_SHIPPED_RIGS})
  list(APPEND _hr_rig_files ${PROJECT_SOURCE_DIR}/rigs/${_hr_kind}-left.json ${PROJECT_SOURCE_DIR}/rigs/${_hr_kind}-right.json)
endforeach()
string(REPLACE ";" "," _hr_kinds "${HANDRETARGET_SHIPPED_RIGS}")
set(_hr_rigs_header ${CMAKE_CURRENT_BINARY_DIR}/generated/shipped_rigs_data.h)
add_custom_command(OUTPUT ${_hr_rigs_header}
  COMMAND ${CMAKE_COMMAND} -DOUT=${_hr_rigs_header} -DRIGS_DIR=${PROJECT_SOURCE_DIR}/rigs -DKINDS=${_hr_kinds}
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_rigs.cmake
  DEPENDS ${_hr_rig_files} ${PROJECT_SOURCE_DIR}/cmake/embed_rigs.cmake
  COMMENT "Embedding the shipped rigs (rigs/*.json)")
target_sources(handretarget PRIVATE ${_hr_rigs_header})
target_include_directories(handretarget PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
