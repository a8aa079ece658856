# ctest fixture: a small 5-finger FCNN model file for the package and Unity-client tests.
#   cmake -DTRAIN=<handretarget-train> -DCONFIG=<configs/fcnn.json> -DOUT_DIR=<dir> [-DEMULATOR=wine] -P make_model.cmake
# Writes OUT_DIR/synth5.csv and OUT_DIR/fcnn5.hrm (published FCNN, 2 epochs: accuracy is beside
# the point, the tests check that every path computes the same angles from it).
foreach(v TRAIN CONFIG OUT_DIR)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "make_model.cmake: -D${v}=... is required")
  endif()
endforeach()
file(MAKE_DIRECTORY ${OUT_DIR})
# EMULATOR: what runs a cross-built TRAIN (wine), empty otherwise.
execute_process(COMMAND ${EMULATOR} ${TRAIN} synth --fingers 5 --rows 1500 --seed 5 --out ${OUT_DIR}/synth5.csv
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "handretarget-train synth failed (${rc})")
endif()
execute_process(COMMAND ${EMULATOR} ${TRAIN} --config ${CONFIG} --data ${OUT_DIR}/synth5.csv --out ${OUT_DIR}/fcnn5.hrm
                        --epochs 2 --seed 1
                RESULT_VARIABLE rc OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "handretarget-train failed (${rc})")
endif()
message(STATUS "wrote ${OUT_DIR}/fcnn5.hrm")
